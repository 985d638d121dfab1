"""The GPS/INS integration filter that the diagram flies (seed paper, section II: the uncoupled,
loosely coupled, "aggressive" loosely coupled and tightly coupled schemes).

Plain Python, no Drake: :class:`IntegrationFilter` runs, sample after sample, the covariance
time update of the error-state EKF of :mod:`lvnav.navigation.ekf`, the measurement update of its
scheme at the GPS epochs, the chi-square gates, and the closed-loop feedback of the estimated
errors into the INS and its sensor compensation. It works on a typed state
(:meth:`IntegrationFilter.state_class`, a view over one vector) that holds the INS solution,
the mechanization's own fields, the error state and covariance, and the bookkeeping, so the
navigator system that wraps it (:mod:`lvnav.navigation.integrated`) is a thin shell and a test
drives the very same filter with no diagram.

One small object per scheme (:data:`SCHEME_TYPES`) holds what differs between the schemes: the
measurement it takes, its own state fields, its augmented states, its update at an epoch and
what it does after each covariance step.

- :class:`Uncoupled`: at each GPS fix the INS position and velocity are replaced by the GPS's
  (:func:`lvnav.navigation.ekf.reset_uncoupled`); the position-velocity covariance becomes the
  fix's, and is propagated with the INS error model between fixes. No bias or attitude
  estimation: the INS runs on raw increments. Its attitude error stays the alignment's (a
  gyrocompass heading of degrees), where the first-order model misses the error along the
  thrust: the outputs' covariance adds the second-order term's moment over the increments
  since the reset (:func:`lvnav.navigation.ekf.second_order_attitude_moment`).
- :class:`Loose`: the receiver's own solution (a ``NavSolution`` in L with its 6x6 covariance,
  :func:`lvnav.navigation.gps_solution_L.gps_solution_in_L`) updates the filter at the
  receiver's epochs only, with R = ``loose_r_factor`` times the receiver's covariance. Each
  solution is used once, at its epoch, and the slowly varying part of its error is modelled by
  three fix-error states: the fix's position error is three Gauss-Markov states of the filter
  (``fix_bias_time_s``), so repeated fixes with the same slowly varying error are not averaged
  as if independent. The receiver's covariance P_fix describes the whole error; most of it
  (signal in space, ionosphere: the same metres epoch after epoch) is slow, the thermal noise
  is white. At the first fix the states' covariance becomes (1 - w) P_fix's position block
  (``fix_white_fraction`` w), and each fix's R is P_fix with its position rows and columns
  scaled by sqrt(w) (the velocity, from the Doppler, keeps its whole covariance): the slow and
  white parts add up to the receiver's. The states' stationary 1-sigma then follows each fix's
  (1 - w) P_fix diagonal, and their process noise relaxes them towards it over the correlation
  time: the receiver considers its slow range errors without estimating them
  (:class:`lvnav.navigation.gps_pvt.GpsPvtFilter`), so its covariance follows its geometry
  (VV01 seed 11: the downrange sigma grows from 1.1 m at lift-off, where the states are seeded,
  to 2.6 m at 300 s) rather than shrinking in time.
- :class:`LooseAggressive`: as :class:`Loose` at the epochs; between epochs the last fix is
  extrapolated with the INS's specific-force increments and the onboard gravity (the same
  translational step as the INS, over each covariance step) and applied as a loose measurement
  at every covariance step. The extrapolated fix repeats the fix's error: its n uses (the
  update at the epoch and the n - 1 extrapolations of its GPS period) share one white error, so
  each takes R times n (``aggressive_r_factor``, default n = the covariance steps per GPS
  period): together they count the fix's information once, as :class:`Loose` does, and the
  gate tests each use with R itself. A fix is extrapolated over its own GPS period only:
  without a new fix (a receiver without a fix, an outage, a gated-out fix) the scheme coasts
  as :class:`Loose` does, because a fix carried on by the INS's own increments measures
  nothing but the INS.
- :class:`Tight`: pseudoranges and pseudorange rates (``GpsObservables``) update the 17-state
  filter (with the receiver clock bias and drift, then k_I, the broadcast ionosphere's scale
  error, and one signal-in-space range bias per receiver channel) satellite by satellite
  (:func:`lvnav.navigation.ekf.update_tight`), with the modelled ionospheric and tropospheric
  delays of the receiver's own PVT (:func:`lvnav.navigation.gps_pvt.atmospheric_corrections`).
  The clock states are initialized at the first epoch with any satellites from the median
  residuals (:func:`lvnav.navigation.ekf.clock_from_pseudoranges`) unless ``clock0`` is given.

The mechanization (the strapdown's or the gyro-stabilized platform's) is an object of its own
with ``fields`` (its state fields), ``initialize`` (them, at the start), ``step`` (one sample
on compensated measurements),
``correct`` (apply the estimated errors) and ``mid_step_attitude`` (the sensor axes over a
covariance step, None for the platform, whose accelerometers sit on L):
:class:`lvnav.navigation.strapdown.StrapdownMechanization`,
:class:`lvnav.navigation.integrated_platform.PlatformMechanization`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from lvnav import messages as msg
from lvnav.frames import LaunchFrame
from lvnav.models.gnss.geometry import elevation_sines
from lvnav.models.processes import gauss_markov_step
from lvnav.navigation import ekf
from lvnav.navigation.filter_config import FilterHealthConfig
from lvnav.navigation.filter_health import HealthMonitor
from lvnav.navigation.gps_pvt import atmospheric_corrections, atmospheric_rates
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.strapdown import samples_per_cycle, translational_step_xyz

INS_FIELDS = (
    ("t", 1, "s"),  # time of the last consumed sensor sample (the start time before any)
    ("samples", 1, "1"),  # sensor samples consumed
    ("p_L", 3, "m"),  # the (corrected) INS position, at t
    ("v_L", 3, "m/s"),  # inertial velocity, at t
    ("q_LB", 4, "1"),  # attitude B to L, at t
    ("w_IB_B", 3, "rad/s"),  # mean compensated body rate over the last sample
    ("t_prev", 1, "s"),  # the sample before: time, and the INS solution then (uncorrected
    ("p_prev_L", 3, "m"),  # by this sample's update), for a fix one sample late
    ("v_prev_L", 3, "m/s"),
)
"""The INS solution's fields of an integrated navigator's state (every mechanization)."""


def filter_fields(n_states: int, health_size: int) -> tuple:
    """The filter's own fields of the state, for an error state of n_states and a health
    monitor's vector of health_size."""
    return (
        ("b_a_B", 3, "m/s^2"),  # accelerometer bias estimate fed back so far
        ("b_g_B", 3, "rad/s"),  # gyro bias estimate fed back so far
        ("k_g_B", 3, "rad s/m"),  # gyro drift per X_B specific force fed back, (rad/s)/(m/s^2)
        ("x", n_states, "SI"),  # error state (ekf ordering, then the augmented states)
        ("P", n_states * n_states, "SI"),  # its covariance (an (n, n) view)
        ("t_cov", 1, "s"),  # start of the current covariance step
        ("n_cov", 1, "1"),  # samples accumulated in it
        ("dW_cov_L", 3, "m/s"),  # sum of the compensated dv_L over the step
        ("dS_cov_L", 3, "m"),  # its integral over the step
        ("q_cov_LB", 4, "1"),  # attitude at the step's start
        ("f_prev_B", 3, "m/s^2"),  # the previous covariance step's mean specific force in B
        ("t_gps", 1, "s"),  # t_s of the last consumed GPS epoch (-inf: none)
        ("n_epochs", 1, "1"),  # GPS epochs used (matched to a sensor instant)
        ("n_skipped", 1, "1"),  # new GPS epochs not matching a sensor instant (ignored)
        ("n_used", 1, "1"),  # measurements accepted (a fix counts 1, a tight epoch 2 per sat)
        ("n_rejected", 1, "1"),  # measurements rejected by the gates
        ("nis_last", 1, "1"),  # NIS of the last update (tight: mean of its scalar NIS)
        ("nis_sum", 1, "1"),  # sum of the NIS of the accepted measurements (block, per update)
        ("nis_dof", 1, "1"),  # and of their degrees of freedom
        ("aided_s", 1, "s"),  # the GPS periods of the epochs with a measurement accepted
        ("health", health_size, "1"),  # the filter's health monitor (filter_health.py)
    )


@dataclasses.dataclass(frozen=True)
class AugmentedStates:
    """First-order Gauss-Markov states appended to the core error state: one correlation
    time (s, inf: a random constant) and one prior 1-sigma per state."""

    time_s: tuple[float, ...] = ()
    sigma: tuple[float, ...] = ()

    def __add__(self, other: AugmentedStates) -> AugmentedStates:
        return AugmentedStates(self.time_s + other.time_s, self.sigma + other.sigma)

    @property
    def size(self) -> int:
        return len(self.time_s)


# --- the schemes -----------------------------------------------------------------------------


class Scheme:
    """What one integration scheme does; the base is the part they share."""

    name = ""
    measurement = "solution"  # the GPS input it reads: "solution" (a fix) or "observables"

    def __init__(self, options: dict):
        self.options = options

    def fields(self) -> tuple:
        """The scheme's own state fields."""
        return ()

    def augmented(self) -> AugmentedStates:
        """The scheme's augmented states, after the core."""
        return AugmentedStates()

    def initialize(self, filt: IntegrationFilter, st) -> None:
        """Set the scheme's fields in the initial state."""

    def augmented_sigmas(self, filt: IntegrationFilter, st, sigma):
        """The augmented states' stationary 1-sigma for this covariance step."""
        return sigma

    def augmented_times(self, filt: IntegrationFilter, st, r_L, time_s):
        """The augmented states' correlation times for this covariance step (r_L the
        geocentric position in L, m)."""
        return time_s

    def after_propagation(self, filt, st, t, t_cov, dt, W, Sg, x, P, pseudo) -> None:
        """What follows each covariance step (x, P the propagated filter)."""

    def update(self, filt: IntegrationFilter, st, t, m, late: bool) -> None:
        raise NotImplementedError

    def output_covariance(self, st, P_pv):
        """The 6x6 covariance of (p_L, v_L) that the navigator publishes."""
        return P_pv

    def pseudo_updates(self, st) -> float:
        return 0.0

    def clock(self, st) -> tuple[float, float]:
        return math.nan, math.nan

    @staticmethod
    def _working_copies(st, late: bool):
        """(x, P, p_now, v_now, p_ref, v_ref): copies of the filter and of the INS solution now,
        and the solution an epoch's innovation is formed against (the previous sample's for a
        late epoch)."""
        p_now, v_now = st.p_L.copy(), st.v_L.copy()
        return (st.x.copy(), st.P.copy(), p_now, v_now,
                st.p_prev_L.copy() if late else p_now, st.v_prev_L.copy() if late else v_now)


class Uncoupled(Scheme):
    """The INS position and velocity replaced by each GPS fix (module docstring)."""

    name = "uncoupled"

    def fields(self):
        return (("dS_reset_L", 3, "m"),  # the specific force's position and velocity
                ("dW_reset_L", 3, "m/s"),  # increments since the last reset, in L
                ("P_2nd", 36, "SI"))  # their attitude-error second-order moment (6 x 6)

    def after_propagation(self, filt, st, t, t_cov, dt, W, Sg, x, P, pseudo):
        dS = st.dS_reset_L
        dW = st.dW_reset_L
        dS += dW * dt + Sg
        dW += W
        st.P_2nd = ekf.second_order_attitude_moment(P[ekf.PHI, ekf.PHI], dS, dW)

    def update(self, filt, st, t, m, late):
        x, P, p_now, v_now, p_ref, v_ref = self._working_copies(st, late)
        R = filt.fix_covariance(m)
        y = np.concatenate([m.p_L, m.v_L]) - np.concatenate([p_ref, v_ref])
        P_pv = P[:6, :6] + st.P_2nd.reshape(6, 6)
        st.nis_last = float(y @ np.linalg.solve(P_pv + R, y))
        # carry a late fix forward by the INS's own increment over the sample
        pz = m.p_L + (p_now - p_ref)
        vz = m.v_L + (v_now - v_ref)
        p, v, P = ekf.reset_uncoupled(pz, vz, P, R)
        filt.mechanization.correct(st, p - p_now, v - v_now, np.zeros(3))
        x[:6] = 0.0
        st.x = x
        st.P = P
        st.dS_reset_L = 0.0
        st.dW_reset_L = 0.0
        st.P_2nd = 0.0
        st.n_used += 1.0
        filt.aided(st)
        filt.monitor.epoch(st.health, t, st.nis_last, 6.0, 1, 1)

    def output_covariance(self, st, P_pv):
        return P_pv + st.P_2nd.reshape(6, 6)


class Loose(Scheme):
    """The receiver's fix as the measurement, with three fix-error states (module docstring)."""

    name = "loose"

    def __init__(self, options):
        super().__init__(options)
        sigma = options["fix_bias_sigma_m"]
        self.has_fix_bias = sigma is None or sigma > 0.0
        self.bias_from_fix = self.has_fix_bias and sigma is None
        w = float(options["fix_white_fraction"])
        self.white = w if self.has_fix_bias else 1.0
        r = np.sqrt(np.array([self.white] * 3 + [1.0] * 3))
        self.R_white = np.outer(r, r)  # a fix's covariance times this: its white part
        # from the first fix: until then a prior as wide as a fix without covariance
        self.prior_sigma = (options["default_fix_sigmas"][0] if sigma is None else sigma)

    def fields(self):
        return (("fix_bias_sigma_L", 3, "m"),)  # fix-error states' 1-sigma (last fix; nan: unset)

    def augmented(self):
        if not self.has_fix_bias:
            return AugmentedStates()
        return AugmentedStates((float(self.options["fix_bias_time_s"]),) * 3,
                               (float(self.prior_sigma),) * 3)

    def initialize(self, filt, st):
        st.fix_bias_sigma_L = (math.nan if self.bias_from_fix
                               else float(self.prior_sigma) if self.has_fix_bias else 0.0)

    def augmented_sigmas(self, filt, st, sigma):
        if self.bias_from_fix and np.isfinite(st.fix_bias_sigma_L[0]):
            sigma = sigma.copy()
            b = filt.fix_bias - filt.n_core
            sigma[b:b + 3] = st.fix_bias_sigma_L
        return sigma

    def update(self, filt, st, t, m, late):
        x, P, p_now, v_now, p_ref, v_ref = self._working_copies(st, late)
        z = np.concatenate([m.p_L, m.v_L])
        R = filt.fix_covariance(m)
        if self.has_fix_bias:
            if self.bias_from_fix:
                if not np.isfinite(st.fix_bias_sigma_L[0]):
                    self._seed_fix_bias(filt, st, x, P, R[:3, :3])
                # the states' stationary level follows the fix's slow variance: they relax
                # towards it over the correlation time as the receiver's geometry changes
                st.fix_bias_sigma_L = np.sqrt((1.0 - self.white) * np.diag(R[:3, :3]))
            R = R * self.R_white
        res = ekf.update_loose(x, P, p_ref, v_ref, z, R, filt.gate, filt.fix_bias,
                               self.uses())
        st.nis_last = float(res.nis[0])
        filt.record(st, res)
        st.x = res.x
        st.P = res.P
        if not res.rejected[0]:
            self.accepted(st, t, m, p_now - p_ref, v_now - v_ref, R)
        filt.feedback(st)

    def uses(self) -> float:
        return 1.0

    def accepted(self, st, t, m, dp_late, dv_late, R) -> None:
        """A fix passed the gate."""

    def _seed_fix_bias(self, filt, st, x, P, P_fix_pp):
        """The first fix: the fix-error states take (1 - w) of its position covariance, with
        no correlation to the rest (in place in st, x and P); later fixes only move their
        stationary level (:meth:`update`)."""
        b = slice(filt.fix_bias, filt.fix_bias + 3)
        Pb = (1.0 - self.white) * np.asarray(P_fix_pp, dtype=float)
        x[b] = 0.0
        P[b, :] = 0.0
        P[:, b] = 0.0
        P[b, b] = 0.5 * (Pb + Pb.T)
        st.fix_bias_sigma_L = np.sqrt(np.diag(Pb))


class LooseAggressive(Loose):
    """Loose, plus the last fix extrapolated by the INS at every covariance step (module
    docstring)."""

    name = "loose_aggressive"

    def __init__(self, options):
        super().__init__(options)
        gps_period_s = options["gps_period_s"]
        cov_period_s = options["covariance_period_s"]
        factor = options["aggressive_r_factor"]
        self.fix_uses = (max(1.0, round(gps_period_s / cov_period_s)) if factor is None
                         else float(factor))
        # a fix is extrapolated over its own GPS period only: n - 1 pseudo-updates
        self.extrapolate_s = float(gps_period_s) - 0.5 * float(cov_period_s)

    def fields(self):
        return super().fields() + (
            ("n_pseudo", 1, "1"),  # extrapolated-fix updates accepted
            ("fix_valid", 1, "1"),  # 1 once an extrapolated fix exists
            ("t_fix", 1, "s"),  # time of the fix being extrapolated
            ("p_fix_L", 3, "m"),  # the extrapolated fix, at t_cov
            ("v_fix_L", 3, "m/s"),
            ("R_fix", 36, "SI"),  # its R, the white part of its covariance (6 x 6)
        )

    def uses(self):
        return self.fix_uses

    def accepted(self, st, t, m, dp_late, dv_late, R):
        st.fix_valid = 1.0  # a gated-out fix is not extrapolated either
        st.t_fix = t
        st.p_fix_L = m.p_L + dp_late
        st.v_fix_L = m.v_L + dv_late
        st.R_fix = R

    def after_propagation(self, filt, st, t, t_cov, dt, W, Sg, x, P, pseudo):
        if st.fix_valid > 0.5 and t - st.t_fix > self.extrapolate_s:
            st.fix_valid = 0.0  # no fix for too long: stop extrapolating the last
        if not st.fix_valid > 0.5:
            return
        pf, vf, _ = translational_step_xyz(tuple(st.p_fix_L.tolist()),
                                           tuple(st.v_fix_L.tolist()), tuple(W.tolist()),
                                           tuple(Sg.tolist()), dt, t_cov, filt.onboard)
        st.p_fix_L = pf
        st.v_fix_L = vf
        if pseudo:
            R = st.R_fix.reshape(6, 6)
            res = ekf.update_loose(x, P, st.p_L, st.v_L, np.concatenate([pf, vf]), R,
                                   filt.gate, filt.fix_bias, self.fix_uses)
            if not res.rejected[0]:
                st.n_pseudo += 1.0
            st.x = res.x
            st.P = res.P
            filt.feedback(st)

    def pseudo_updates(self, st):
        return float(st.n_pseudo)


class Tight(Scheme):
    """Pseudoranges and pseudorange rates as the measurements (module docstring)."""

    name = "tight"
    measurement = "observables"

    def __init__(self, options):
        super().__init__(options)
        self.iono = options["iono_scale_sigma"] > 0.0
        self.tropo = options["tropo_scale_sigma"] > 0.0
        self.n_scales = int(self.iono) + int(self.tropo)  # the model-scale states k_I, k_T
        self.slots = int(options["range_bias_channels"])
        self.ure = float(options["ure_sigma_m"])
        self.rate_floor = float(options["rate_sigma_floor_m_s"])
        self.atmosphere = bool(options["correct_atmosphere"])
        self.mask_rad = math.radians(float(options["elevation_mask_deg"]))
        self.tropo_mask_rad = math.radians(float(options["tropo_mask_deg"]))
        self.tropo_mask_height = float(options["tropo_mask_height_m"])
        self.iono_rate_sigma = float(options["iono_rate_sigma"])
        self.tropo_rate_sigma = float(options["tropo_rate_sigma"])
        self.sis_white = 0.0 if self.slots else float(options["sis_sigma_m"])
        self.iono_height = float(options["iono_scale_height_m"])
        self.iono_ray = float(options["iono_ray_sigma"])
        # the rays' shares of the ionosphere's error as one state per channel (k_I of the ray)
        self.ray_states = bool(options["iono_ray_states"]) and self.iono_ray > 0.0 \
            and self.slots > 0
        self.tropo_sigma = float(options["tropo_model_sigma"])
        self.multipath = (float(options["multipath_zenith_sigma_m"]),
                          float(options["multipath_horizon_sigma_m"]),
                          math.radians(float(options["multipath_elevation_scale_deg"])))

    def fields(self):
        return (("clock_init", 1, "1"),  # 1 once the clock states are initialized
                ("slot_prn", self.slots, "1"))  # PRN of each range-bias channel (0: free)

    def augmented(self):
        iono = (AugmentedStates((math.inf,), (float(self.options["iono_scale_sigma"]),))
                if self.iono else AugmentedStates())
        tropo = (AugmentedStates((math.inf,), (float(self.options["tropo_scale_sigma"]),))
                 if self.tropo else AugmentedStates())
        bias = AugmentedStates((float(self.options["sis_time_s"]),) * self.slots,
                               (float(self.options["sis_sigma_m"]),) * self.slots)
        rays = (AugmentedStates((math.inf,) * self.slots, (self.iono_ray,) * self.slots)
                if self.ray_states else AugmentedStates())
        return iono + tropo + bias + rays

    def augmented_times(self, filt, st, r_L, time_s):
        """k_I decorrelates over iono_scale_height_m of climb: a Gauss-Markov process in
        height, whose correlation time at the vertical speed v_up is that height / |v_up|."""
        if not (self.iono and math.isfinite(self.iono_height)):
            return time_s
        v_up = abs(float(st.v_L @ r_L) / float(np.linalg.norm(r_L)))
        times = time_s.copy()
        times[0] = self.iono_height / v_up if v_up > 0.0 else math.inf
        if self.ray_states:
            times[self.n_scales + self.slots:] = times[0]
        return times

    def range_rate_variances(self, sin_el, iono, tropo, iono_rate, tropo_rate):
        """The variances (m^2, (m/s)^2; each (k,)) that the tight filter adds to each ray's
        thermal noise beside its states: the white range error ure_sigma_m, the airframe
        multipath of DO-229 at the ray's elevation, the rays' own shares of the broadcast
        ionosphere's error (iono_ray_sigma times the modelled delay and its rate: k_I holds
        the part common to every ray) and of the troposphere model's (tropo_model_sigma
        times the modelled delay); on the rates the floor and the relative errors of the
        modelled delays' rates (iono_rate_sigma, tropo_rate_sigma: the models' height
        profiles, whose slopes the climb turns into rates, are less sure than their totals)."""
        a, b, scale = self.multipath
        el = np.arcsin(np.clip(sin_el, -1.0, 1.0))
        mp = a + b * np.exp(-np.maximum(el, 0.0) / scale) if scale > 0.0 else a + 0.0 * el
        ray = 0.0 if self.ray_states else self.iono_ray  # white unless the rays have states
        var_p = self.ure**2 + mp**2 + (ray * iono) ** 2 + (self.tropo_sigma * tropo) ** 2
        var_d = (self.rate_floor**2 + (self.iono_rate_sigma * iono_rate) ** 2
                 + (self.tropo_rate_sigma * tropo_rate) ** 2)
        return var_p, var_d

    def initialize(self, filt, st):
        clock0 = self.options["clock0"]
        if clock0 is not None:
            st.x[ekf.CLOCK] = clock0[0]
            st.x[ekf.CLOCK_DRIFT] = clock0[1]
            st.clock_init = 1.0

    def clock(self, st):
        if st.clock_init > 0.5:
            return st.x[ekf.CLOCK], st.x[ekf.CLOCK_DRIFT]
        return math.nan, math.nan

    def update(self, filt, st, t, obs, late):
        if len(obs) == 0:
            return
        x, P, _, _, p_ref, v_ref = self._working_copies(st, late)
        frame = filt.frame
        sin_el, height = self._sin_elevation(frame, obs, p_ref)
        mask = self.mask_rad
        if height < self.tropo_mask_height:
            mask = max(mask, self.tropo_mask_rad)
        if mask > -0.5 * math.pi:
            above = sin_el >= math.sin(mask)
            obs = obs.subset(above)
            sin_el = sin_el[above]
        k = len(obs)
        if k == 0:
            return
        sats = (obs.sat_p_E, obs.sat_v_E, obs.sat_clock_s, obs.sat_clock_drift)
        corr = corr_rate = None
        iono = iono_rate = tropo = tropo_rate = np.zeros(k)
        if self.atmosphere:
            p_I = frame.p_I_from_L(p_ref)
            p_E = frame.p_E_from_I(p_I, obs.t_s)
            v_E = frame.v_E_from_I(p_I, frame.v_I_from_L(v_ref), obs.t_s)
            iono, tropo = atmospheric_corrections(obs, p_E)
            iono_rate, tropo_rate = atmospheric_rates(obs, p_E, v_E)
            corr = iono + tropo
            corr_rate = tropo_rate - iono_rate
        rho = np.asarray(obs.pseudorange_m, dtype=float)
        rate = np.asarray(obs.pseudorange_rate_m_s, dtype=float)
        if st.clock_init < 0.5:
            rc = rho if corr is None else rho - corr
            c, d = ekf.clock_from_pseudoranges(frame, obs.t_s, p_ref, v_ref, rc, rate, *sats)
            x[ekf.CLOCK], x[ekf.CLOCK_DRIFT] = c, d
            # the median residual's error is the INS error along the lines of sight plus noise
            P[15:17, :] = 0.0
            P[:, 15:17] = 0.0
            P[ekf.CLOCK, ekf.CLOCK] = float(np.trace(P[:3, :3])) + 25.0 + self.ure**2
            P[ekf.CLOCK_DRIFT, ekf.CLOCK_DRIFT] = float(np.trace(P[3:6, 3:6])) + 1.0
            st.clock_init = 1.0
        # the measurement-error states' columns: k_I (the modelled delay, and minus its rate
        # on the rates), k_T (the modelled tropospheric delay and its rate), then each
        # satellite's range bias (ranges only)
        H_extra = np.zeros((2 * k, filt.n - ekf.N_TIGHT))
        if self.iono:
            H_extra[:k, 0] = iono
            H_extra[k:, 0] = -iono_rate
        if self.tropo:
            j = int(self.iono)
            H_extra[:k, j] = tropo
            H_extra[k:, j] = tropo_rate
        channel = self._assign_channels(filt, st, obs.prn, x, P)
        have = channel >= 0
        rows = np.flatnonzero(have)
        H_extra[rows, filt.bias0 - ekf.N_TIGHT + channel[have]] = 1.0
        if self.ray_states:
            cols = filt.bias0 + self.slots - ekf.N_TIGHT + channel[have]
            H_extra[rows, cols] = iono[have]
            H_extra[k + rows, cols] = -iono_rate[have]
        add_p, add_d = self.range_rate_variances(sin_el, iono, tropo, iono_rate, tropo_rate)
        var_p = (np.asarray(obs.sigma_pseudorange_m, dtype=float) ** 2 + add_p
                 + np.where(have, 0.0, self.sis_white**2))
        s_d = np.sqrt(np.asarray(obs.sigma_rate_m_s, dtype=float) ** 2 + add_d)
        res = ekf.update_tight(x, P, frame, obs.t_s, p_ref, v_ref, rho, rate, *sats,
                               np.sqrt(var_p), s_d, filt.gate, corr, corr_rate, H_extra)
        st.nis_last = float(np.mean(res.nis))
        filt.record(st, res)
        st.x = res.x
        st.P = res.P
        filt.feedback(st)

    @staticmethod
    def _sin_elevation(frame, obs, p_ref):
        """(the sine of each satellite's elevation seen from the estimated position (the local
        vertical of the ellipsoid), that position's height m). The elevation mask keeps those
        at or above it: from altitude the receiver tracks satellites below its horizon, whose
        rays cross the ionosphere's F layer sideways, where the broadcast model (a ground
        user's, clipped at the horizon) says nothing; below tropo_mask_height_m, where the
        troposphere model's mapping function is far from the air's at low elevations, the
        mask is at least tropo_mask_deg."""
        return elevation_sines(obs.sat_p_E, frame.p_E_from_I(frame.p_I_from_L(p_ref), obs.t_s))

    def _assign_channels(self, filt, st, prns, x, P):
        """The range-bias channel of each satellite (-1: none), in place in st, x and P.

        A satellite keeps its channel while it is tracked; a new one takes a channel whose
        satellite is no longer tracked (the first free), whose state restarts from zero with
        its prior variance and no correlation (a new satellite's error is independent).
        """
        prns = np.asarray(prns, dtype=int)
        channel = np.full(prns.size, -1)
        if self.slots == 0:
            return channel
        slot_prn = st.slot_prn.astype(int)
        tracked = set(prns.tolist())
        for i, prn in enumerate(prns):
            hit = np.flatnonzero(slot_prn == prn)
            if hit.size:
                channel[i] = hit[0]
        for i in np.flatnonzero(channel < 0):
            free = [j for j in range(self.slots)
                    if slot_prn[j] not in tracked or slot_prn[j] == 0]
            if not free:
                break
            j = free[0]
            slot_prn[j] = prns[i]
            channel[i] = j
            for idx in ((filt.bias0 + j, filt.bias0 + self.slots + j) if self.ray_states
                        else (filt.bias0 + j,)):
                x[idx] = 0.0
                P[idx, :] = 0.0
                P[:, idx] = 0.0
                P[idx, idx] = filt.aug_sigma[idx - filt.n_core] ** 2
        st.slot_prn = slot_prn
        return channel


DEFAULT_HEALTH = FilterHealthConfig()
"""The health monitor's thresholds by default (a scenario's ``filter.health``)."""

SCHEME_TYPES = {s.name: s for s in (Uncoupled, Loose, LooseAggressive, Tight)}
SCHEMES = tuple(SCHEME_TYPES)
"""The integration schemes."""


# --- the filter ------------------------------------------------------------------------------


class IntegrationFilter:
    """The GPS/INS integration filter around one INS mechanization (module docstring).

    Args:
        onboard: the onboard model (gravity of the aggressive scheme's extrapolation).
        frame: the launch frame L (the tight scheme's geometry, the geocentric position).
        scheme: one of :data:`SCHEMES`.
        mechanization: the INS (``fields``, ``step``, ``correct``, ``mid_step_attitude``,
            ``platform``, ``g_sensitivity``).
        noise: the INS's process noise (:class:`ekf.ProcessNoise`); its accelerometer gain
            time is set to accel_gain_time_s (None: gps_period_s), its clock noise dropped
            unless the scheme is tight.
        P0: the initial covariance of the 15 INS error states (15, 15), or of the whole state;
            the clock and augmented states get their own sigmas.
        period_s: the sensor's sample period, s; gps_period_s: the GPS epoch period, s.
        options: the filter's options (:class:`lvnav.navigation.integrated.IntegratedNavigator`
            lists them; :class:`lvnav.navigation.filter_config.FilterConfig` in a scenario).
    """

    def __init__(self, onboard: OnboardModel, frame: LaunchFrame, scheme: str, mechanization,
                 noise: ekf.ProcessNoise, P0, period_s: float, gps_period_s: float, *,
                 gate_probability: float = 0.9999, covariance_period_s: float = 0.1,
                 clock0=None, sigma_clock0_m: float = 3.0e4,
                 sigma_clock_drift0_m_s: float = 30.0, ure_sigma_m: float = 0.5,
                 rate_sigma_floor_m_s: float = 0.02, correct_atmosphere: bool = True,
                 loose_r_factor: float = 1.0, aggressive_r_factor: float | None = None,
                 default_fix_sigmas=(10.0, 0.5), range_bias_channels: int = 12,
                 sis_sigma_m: float = 1.0, sis_time_s: float = math.inf,
                 iono_scale_sigma: float = 0.5, iono_scale_height_m: float = 70.0e3,
                 iono_ray_sigma: float = 0.3, iono_ray_states: bool = True,
                 tropo_scale_sigma: float = 0.05,
                 tropo_model_sigma: float = 0.05,
                 multipath_zenith_sigma_m: float = 0.13, multipath_horizon_sigma_m: float = 0.53,
                 multipath_elevation_scale_deg: float = 10.0,
                 iono_rate_sigma: float = 1.0, tropo_rate_sigma: float = 0.2,
                 elevation_mask_deg: float = 0.0, tropo_mask_deg: float = 5.0,
                 tropo_mask_height_m: float = 40.0e3,
                 fix_bias_sigma_m: float | None = None,
                 fix_bias_time_s: float = 400.0, fix_white_fraction: float = 0.37,
                 g_sensitivity_sigma: float = 0.0, accel_gain_time_s: float | None = 5.0,
                 gain_bias_kick: bool = True,
                 health: FilterHealthConfig = DEFAULT_HEALTH):
        if scheme not in SCHEME_TYPES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        if not 0.0 < fix_white_fraction <= 1.0:
            raise ValueError(f"fix_white_fraction must be in (0, 1], got {fix_white_fraction}")
        self.n_cov = samples_per_cycle(period_s, covariance_period_s, "covariance_period_s")
        options = dict(
            gate_probability=gate_probability, covariance_period_s=covariance_period_s,
            clock0=clock0, ure_sigma_m=ure_sigma_m, rate_sigma_floor_m_s=rate_sigma_floor_m_s,
            correct_atmosphere=correct_atmosphere, aggressive_r_factor=aggressive_r_factor,
            default_fix_sigmas=default_fix_sigmas, range_bias_channels=range_bias_channels,
            sis_sigma_m=sis_sigma_m, sis_time_s=sis_time_s, iono_scale_sigma=iono_scale_sigma,
            iono_scale_height_m=iono_scale_height_m, iono_ray_sigma=iono_ray_sigma,
            iono_ray_states=iono_ray_states,
            tropo_scale_sigma=tropo_scale_sigma, tropo_model_sigma=tropo_model_sigma,
            multipath_zenith_sigma_m=multipath_zenith_sigma_m,
            multipath_horizon_sigma_m=multipath_horizon_sigma_m,
            multipath_elevation_scale_deg=multipath_elevation_scale_deg,
            iono_rate_sigma=iono_rate_sigma, tropo_rate_sigma=tropo_rate_sigma,
            elevation_mask_deg=elevation_mask_deg, tropo_mask_deg=tropo_mask_deg,
            tropo_mask_height_m=tropo_mask_height_m, fix_bias_sigma_m=fix_bias_sigma_m,
            fix_bias_time_s=fix_bias_time_s,
            fix_white_fraction=fix_white_fraction, gps_period_s=gps_period_s)
        self.scheme = SCHEME_TYPES[scheme](options)
        self.onboard = onboard
        self.frame = frame
        self.mechanization = mechanization
        self.platform = bool(mechanization.platform)
        self.tight = scheme == "tight"
        self.n_core = ekf.N_TIGHT if self.tight else ekf.N_INS
        if not self.tight:
            noise = dataclasses.replace(noise, clock_bias_psd=0.0, clock_drift_psd=0.0)
        self.gain_bias_kick = bool(gain_bias_kick)
        gain_time_s = gps_period_s if accel_gain_time_s is None else accel_gain_time_s
        self.noise = dataclasses.replace(noise, accel_gain_time_s=float(gain_time_s))
        augmented = self.scheme.augmented()
        self.fix_bias = self.n_core if isinstance(self.scheme, Loose) and augmented.size else None
        self.bias0 = self.n_core + (self.scheme.n_scales if self.tight else 0)
        self.kg = None
        if not self.platform and g_sensitivity_sigma > 0.0:  # uncoupled: in its covariance only
            self.kg = self.n_core + augmented.size
            augmented = augmented + AugmentedStates((math.inf,) * 3,
                                                    (float(g_sensitivity_sigma),) * 3)
        self.augmented = augmented
        self._aug_T = np.array(augmented.time_s, dtype=float)
        self.aug_sigma = np.array(augmented.sigma, dtype=float)
        self.n = self.n_core + augmented.size
        self.gate = float(gate_probability)
        self.gps_period_s = float(gps_period_s)
        self.monitor = HealthMonitor.from_config(health)
        self._r_loose = float(loose_r_factor)
        sp, sv = default_fix_sigmas
        self._R_default = np.diag([sp**2] * 3 + [sv**2] * 3)
        self._P0 = self._full_covariance(P0, sigma_clock0_m, sigma_clock_drift0_m_s)
        self.layout = msg.VectorLayout(
            "IntegratedNavigatorState",
            list(INS_FIELDS) + list(mechanization.fields)
            + list(filter_fields(self.n, self.monitor.size))
            + list(self.scheme.fields()))
        self.State = self.layout.typed({"P": (self.n, self.n)})

    def _full_covariance(self, P0, sigma_clock0_m, sigma_clock_drift0_m_s):
        n, nc = self.n, self.n_core
        P = np.array(P0, dtype=float)
        if P.shape == (ekf.N_INS, ekf.N_INS) and nc == ekf.N_TIGHT:
            P17 = np.zeros((nc, nc))
            P17[:15, :15] = P
            P17[15, 15] = sigma_clock0_m**2
            P17[16, 16] = sigma_clock_drift0_m_s**2
            P = P17
        if P.shape == (nc, nc) and n > nc:
            Pa = np.zeros((n, n))
            Pa[:nc, :nc] = P
            Pa[nc:, nc:] = np.diag(self.aug_sigma**2)
            P = Pa
        if P.shape != (n, n):
            raise ValueError(f"P0 must be ({nc}, {nc}) or ({n}, {n}) for scheme "
                             f"{self.scheme.name!r}, got {P.shape}")
        return 0.5 * (P + P.T)

    def initial_state(self, t0_s: float, p0_L, v0_L, q0_LB):
        """The state at t0_s: the INS solution given, zero errors, P0 (a new typed state)."""
        q0 = np.asarray(q0_LB, dtype=float)
        q0 = q0 / np.linalg.norm(q0)
        st = self.State.zeros()
        st.t = t0_s
        st.p_L = p0_L
        st.v_L = v0_L
        st.q_LB = q0
        st.t_prev = t0_s
        st.p_prev_L = p0_L
        st.v_prev_L = v0_L
        st.P = self._P0
        st.t_cov = t0_s
        st.q_cov_LB = q0
        st.t_gps = -math.inf
        st.nis_last = math.nan
        st.health = self.monitor.initial()
        self.scheme.initialize(self, st)
        self.mechanization.initialize(st, t0_s, p0_L, v0_L)
        return st

    # -- one sensor sample -----------------------------------------------------------------

    def sample(self, st, u, t: float, message) -> bool:
        """Consume one sensor sample u ending at t (in place in st), with the GPS input's
        value ``message`` (None when unconnected). False for the zero-length sample at the
        start instant (nothing done)."""
        t_last = float(st.t)
        if t <= t_last:
            return False
        h = t - t_last
        p_old = st.p_L.copy()
        v_old = st.v_L.copy()
        dW = self.mechanization.step(st, u, t, t_last, h)
        # covariance-step accumulators
        W = st.dW_cov_L
        Sg = st.dS_cov_L
        for i in range(3):
            Sg[i] += (W[i] + 0.5 * dW[i]) * h
            W[i] += dW[i]
        st.n_cov += 1.0
        st.t = t
        st.samples += 1.0
        st.t_prev = t_last
        st.p_prev_L = p_old
        st.v_prev_L = v_old
        epoch = None if message is None else self._new_epoch(st, message, t, t_last, h)
        if st.n_cov >= self.n_cov or (epoch is not None and st.n_cov > 0):
            self.covariance_step(st, t, pseudo=epoch is None)
        if epoch is not None:
            st.n_epochs += 1.0
            self.scheme.update(self, st, t, *epoch)
        return True

    def _new_epoch(self, st, m, t, t_last, h):
        """(message, late) of a new GPS epoch to use at this sample, or None.

        Within half a sample of this sample's time: against the INS now; within half a sample
        of the previous sample's time (a producer with a discrete update is read one sample
        late): against the INS solution saved then (late). Any other new epoch is counted and
        ignored."""
        t_m = m.t_s
        if not t_m > st.t_gps:  # also rejects nan (no epoch yet)
            return None
        if not self.tight and not m.valid:
            return None  # an invalid solution is not an epoch to use; wait for a valid one
        st.t_gps = t_m
        tol = 0.5 * h
        if abs(t_m - t) <= tol:
            return m, False
        if abs(t_m - t_last) <= tol:
            return m, True
        st.n_skipped += 1.0
        return None

    def covariance_step(self, st, t: float, pseudo: bool) -> None:
        """The covariance time update over the running step, which ends at t."""
        t_cov = float(st.t_cov)
        dt = t - t_cov
        W = st.dW_cov_L.copy()
        Sg = st.dS_cov_L.copy()
        R_mid = self.mechanization.mid_step_attitude(st.q_cov_LB, st.q_LB)
        x = st.x.copy()
        P = st.P
        r_L = ekf.geocentric_L(self.frame, st.p_L)
        if self.n > self.n_core:
            sigma = self.scheme.augmented_sigmas(self, st, self.aug_sigma)
            times = self.scheme.augmented_times(self, st, r_L, self._aug_T)
            decay, q_aug = gauss_markov_step(dt, times, sigma)
            coupling = None
            if self.kg is not None:  # d(phi)/dt = -R_LB dk_g f_x, f_x the step's mean
                f_x = float(R_mid[:, 0] @ W) / dt
                F_ca = np.zeros((self.n_core, 3))
                F_ca[ekf.PHI] = -R_mid * f_x
                coupling = (self.kg - self.n_core, F_ca)
            x, P = ekf.propagate_augmented(x, P, self.n_core, decay, q_aug, W / dt, R_mid, r_L,
                                           dt, self.noise, self.platform, coupling)
        else:
            x, P = ekf.propagate(x, P, W / dt, R_mid, r_L, dt, self.noise, self.platform)
        if (self.noise.accel_bias_time_s < math.inf
                or self.noise.gyro_bias_time_s < math.inf):
            st.b_a_B, st.b_g_B = ekf.propagate_bias_estimates(st.b_a_B, st.b_g_B, dt,
                                                              self.noise)
        if R_mid is not None and self.gain_bias_kick and self.noise.accel_gain_sigma > 0.0:
            # the bias states hold the gain errors' share f x SF of the last thrust: when the
            # specific force changes by df, that share is wrong by up to sigma_gain |df|
            f_B = R_mid.T @ W / dt
            df = float(np.linalg.norm(f_B - st.f_prev_B)) if np.any(st.f_prev_B) else 0.0
            k = ekf.BA.start
            for i in range(3):
                P[k + i, k + i] += (self.noise.accel_gain_sigma * df) ** 2
            st.f_prev_B = f_B
        st.x = x
        st.P = P
        self.scheme.after_propagation(self, st, t, t_cov, dt, W, Sg, x, P, pseudo)
        self.monitor.covariance(st.health, t, st.P, self.covariance_L(st))
        st.t_cov = t
        st.n_cov = 0.0
        st.dW_cov_L = 0.0
        st.dS_cov_L = 0.0
        st.q_cov_LB = st.q_LB

    def fix_covariance(self, m) -> np.ndarray:
        """R of a fix: its covariance (or the default sigmas') times ``loose_r_factor``."""
        R = self._R_default if m.covariance is None else np.asarray(m.covariance)
        return R * self._r_loose

    def feedback(self, st) -> None:
        """The closed loop (:func:`ekf.feedback`): the estimated errors correct the INS, the
        bias errors join the fed-back estimates, and those error states return to zero (the
        clock and measurement-error states are whole states and stay)."""
        dp, dv, phi, st.b_a_B, st.b_g_B, k_g, x = ekf.feedback(
            st.x, st.b_a_B, st.b_g_B, k_g_B=st.k_g_B, k_g_index=self.kg)
        self.mechanization.correct(st, dp, dv, phi)
        st.k_g_B = k_g
        st.x = x

    def record(self, st, res: ekf.UpdateResult) -> None:
        """Count an epoch's accepted and rejected measurements, accumulate the block NIS
        y^T S^-1 y of the accepted ones, and show the epoch to the health monitor."""
        st.n_used += res.n_accepted
        st.n_rejected += res.n_rejected
        keep = ~res.rejected if res.rejected.size == res.innovation.size else (
            np.repeat(~res.rejected, res.innovation.size // res.rejected.size))
        nis = 0.0
        if np.any(keep):
            y = res.innovation[keep]
            S = res.S[np.ix_(keep, keep)]
            nis = float(y @ np.linalg.solve(S, y))
            st.nis_sum += nis
            st.nis_dof += float(y.size)
            self.aided(st)
        self.monitor.epoch(st.health, st.t, nis, float(np.count_nonzero(keep)),
                           res.n_accepted + res.n_rejected, res.n_accepted)

    def aided(self, st) -> None:
        """An epoch with a measurement accepted: one GPS period of aiding."""
        st.aided_s += self.gps_period_s

    # -- what the navigator publishes -----------------------------------------------------

    def covariance_L(self, st) -> np.ndarray:
        """The published 6x6 covariance of (p_L m, v_L m/s)."""
        return self.scheme.output_covariance(st, st.P[:6, :6])

