"""The integrated strapdown navigator: SINS mechanization and the GPS/INS filter in one system
(seed paper, section II: uncoupled, loosely coupled, "aggressive" loosely coupled and tightly
coupled integration).

One ``LeafSystem``, :class:`IntegratedStrapdownNavigator`, runs at the IMU rate: the strapdown
mechanization of :mod:`lvnav.navigation.strapdown` on bias-compensated increments, the error-state
EKF of :mod:`lvnav.navigation.ekf` (time update every N samples, measurement update at the GPS
epochs) and the closed-loop feedback of the estimated errors into the INS solution. Everything it
needs to continue lives in one flat discrete state vector (``state_layout``): the INS
solution, the previous sample's increments, the fed-back bias estimates, the error state and its
full covariance, the covariance step's accumulators and the bookkeeping of the GPS epochs, so a
context copied and re-run gives the same answer bit for bit.

Schemes (``scheme``):

- ``"uncoupled"``: at each GPS fix the INS position and velocity are replaced by the GPS's
  (:func:`lvnav.navigation.ekf.reset_uncoupled`); the position-velocity covariance becomes the
  fix's, and is propagated with the INS error model between fixes. No bias or attitude
  estimation: the INS runs on raw increments. Its attitude error stays the alignment's (a
  gyrocompass heading of degrees), where the first-order model misses the error along the
  thrust: the outputs' covariance adds the second-order term's moment over the increments
  since the reset (:func:`lvnav.navigation.ekf.second_order_attitude_moment`).
- ``"loose"``: the receiver's own solution (``gps_solution``, a ``NavSolution`` in L with its 6x6
  covariance, :func:`lvnav.navigation.gps_solution_L.gps_solution_in_L`) updates the filter at
  the receiver's epochs only, with R = ``loose_r_factor`` times the receiver's covariance. The
  receiver's Kalman-filter errors are correlated in time; each of its solutions is used once,
  at its epoch (1 Hz), and the slowly varying part is modelled by the fix-error states below.
- ``"loose_aggressive"``: as ``"loose"`` at the epochs; between epochs the last fix is
  extrapolated with the INS's specific-force increments and the onboard gravity (the same
  translational step as the INS, over each covariance step) and applied as a loose measurement
  at every covariance step. The extrapolated fix repeats the fix's error: its n uses (the
  update at the epoch and the n - 1 extrapolations of its GPS period) share one white error,
  so each takes R times n (``aggressive_r_factor``, default n = the covariance steps per GPS
  period): together they count the fix's information once, as ``"loose"`` does, and the
  gate tests each use with R itself. A fix is extrapolated over its own GPS period only:
  without a new fix (a receiver without a fix, an outage, a gated-out fix) the scheme coasts
  as ``"loose"`` does, because a fix carried on by the INS's own increments measures nothing
  but the INS.
- The loose schemes' correlation of the receiver filter's errors: the fix's position error is
  three Gauss-Markov states of the filter (``fix_bias_time_s``), so repeated fixes with the
  same slowly varying error are not averaged as if independent. The receiver's covariance
  P_fix describes the whole error; most of it (signal in space, ionosphere: the same metres
  epoch after epoch) is slow, the thermal noise is white. At the first fix the states'
  covariance becomes (1 - w) P_fix's position block (``fix_white_fraction`` w), and each fix's
  R is P_fix with its position rows and columns scaled by sqrt(w) (the velocity, from the
  Doppler, keeps its whole covariance): the slow and white parts add up to the receiver's.
  The states' stationary 1-sigma then follows each fix's (1 - w) P_fix diagonal, and their
  process noise relaxes them towards it over the correlation time: the receiver considers
  its slow range errors without estimating them (:class:`lvnav.navigation.gps_pvt.GpsPvtFilter`),
  so its covariance follows its geometry (VV01 seed 11: the downrange sigma grows from 1.1 m
  at lift-off, where the states are seeded, to 2.6 m at 300 s) rather than shrinking in time.
- ``"tight"``: pseudoranges and pseudorange rates (``gps_observables``) update the 17-state
  filter (with the receiver clock bias and drift, then k_I, the broadcast ionosphere's scale
  error, and one signal-in-space range bias per receiver channel) satellite by satellite
  (:func:`lvnav.navigation.ekf.update_tight`), with the modelled ionospheric and tropospheric
  delays of the receiver's own PVT (:func:`lvnav.navigation.gps_pvt.atmospheric_corrections`).
  The clock states are initialized at the first epoch with any satellites from the median
  residuals (:func:`lvnav.navigation.ekf.clock_from_pseudoranges`) unless ``clock0`` is given.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from lvnav import messages as msg
from lvnav.frames import (
    LaunchFrame,
    quat_from_rotation_vector,
    quat_multiply,
    quat_to_rotmat,
)
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.models.processes import gauss_markov_step
from lvnav.navigation import ekf
from lvnav.navigation.gps_pvt import atmospheric_corrections, atmospheric_rates
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.strapdown import (
    _attitude_update,
    _translational_step,
    _velocity_increment_L,
    samples_per_cycle,
)

SCHEMES = ("uncoupled", "loose", "loose_aggressive", "tight")
"""The integration schemes of an :class:`IntegratedNavigator`."""


STRAPDOWN_FIELDS = (
    ("dv_prev_B", 3, "m/s"),  # the last sample's compensated increments (coning, sculling)
    ("dtheta_prev_B", 3, "rad"),
)
"""The strapdown mechanization's own fields of the integrated navigator's state."""


@functools.lru_cache(maxsize=16)
def integrated_state_layout(n_states: int, n_slots: int = 0,
                            ins_fields: tuple = STRAPDOWN_FIELDS) -> msg.VectorLayout:
    """The discrete state of an :class:`IntegratedNavigator` with an n_states filter, n_slots
    range-bias channels and its mechanization's own fields (one vector)."""
    return msg.VectorLayout("IntegratedNavigatorState", [
        ("t", 1, "s"),  # time of the last consumed IMU sample (the start time before any)
        ("samples", 1, "1"),  # IMU samples consumed
        ("p_L", 3, "m"),  # the (corrected) INS position, at t
        ("v_L", 3, "m/s"),  # inertial velocity, at t
        ("q_LB", 4, "1"),  # attitude B to L, at t
        ("w_IB_B", 3, "rad/s"),  # mean compensated body rate over the last sample
        ("t_prev", 1, "s"),  # the sample before: time, and the INS solution then (uncorrected
        ("p_prev_L", 3, "m"),  # by this sample's update), for a fix one sample late
        ("v_prev_L", 3, "m/s"),
        ("b_a_B", 3, "m/s^2"),  # accelerometer bias estimate fed back so far
        ("b_g_B", 3, "rad/s"),  # gyro bias estimate fed back so far
        ("k_g_B", 3, "rad s/m"),  # gyro drift per X_B specific force fed back, (rad/s)/(m/s^2)
        ("x", n_states, "SI"),  # error state (ekf ordering, then the measurement-error states)
        ("P", n_states * n_states, "SI"),  # its covariance, row-major
        ("t_cov", 1, "s"),  # start of the current covariance step
        ("n_cov", 1, "1"),  # samples accumulated in it
        ("dW_cov_L", 3, "m/s"),  # sum of the compensated dv_L over the step
        ("dS_cov_L", 3, "m"),  # its integral over the step
        ("q_cov_LB", 4, "1"),  # attitude at the step's start
        ("t_gps", 1, "s"),  # t_s of the last consumed GPS epoch (-inf: none)
        ("n_epochs", 1, "1"),  # GPS epochs used (matched to an IMU instant)
        ("n_skipped", 1, "1"),  # new GPS epochs not matching an IMU instant (ignored)
        ("n_used", 1, "1"),  # measurements accepted (a fix counts 1, a tight epoch 2 per sat)
        ("n_rejected", 1, "1"),  # measurements rejected by the gates
        ("n_pseudo", 1, "1"),  # extrapolated-fix updates accepted (loose_aggressive)
        ("nis_last", 1, "1"),  # NIS of the last update (tight: mean of its scalar NIS)
        ("clock_init", 1, "1"),  # 1 once the clock states are initialized (tight)
        ("fix_valid", 1, "1"),  # 1 once an extrapolated fix exists (loose_aggressive)
        ("t_fix", 1, "s"),  # time of the fix being extrapolated
        ("p_fix_L", 3, "m"),  # the extrapolated fix, at t_cov
        ("v_fix_L", 3, "m/s"),
        ("R_fix", 36, "SI"),  # its R, the white part of its covariance (6 x 6, row-major)
        ("fix_bias_sigma_L", 3, "m"),  # fix-error states' stationary 1-sigma (last fix; nan: unset)
        ("dS_reset_L", 3, "m"),  # uncoupled: the specific force's position and velocity
        ("dW_reset_L", 3, "m/s"),  # increments since the last reset, in L
        ("P_2nd", 36, "SI"),  # uncoupled: their attitude-error second-order moment (6 x 6)
        ("nis_sum", 1, "1"),  # sum of the NIS of the accepted measurements (block, per update)
        ("nis_dof", 1, "1"),  # and of their degrees of freedom
        ("slot_prn", n_slots, "1"),  # PRN of each range-bias channel (0: free), tight
        *ins_fields,
    ])


FILTER_STATUS = msg.VectorLayout(
    "IntegratedFilterStatus",
    [
        ("t", 1, "s"),  # time of the state (the last consumed IMU sample)
        ("n_measurements_used", 1, "1"),  # accepted measurements, total
        ("n_rejected_total", 1, "1"),  # gated out, total
        ("nis_last", 1, "1"),  # NIS of the last update (nan before any)
        ("sigma_p_L", 3, "m"),  # sqrt of the diagonal of the position covariance, in L
        ("sigma_v_L", 3, "m/s"),  # the same for the velocity
        ("n_epochs", 1, "1"),  # GPS epochs used
        ("n_pseudo", 1, "1"),  # extrapolated-fix updates (loose_aggressive)
        ("clock_m", 1, "m"),  # receiver clock bias times c (tight; nan otherwise)
        ("clock_drift_m_s", 1, "m/s"),  # its rate times c
        ("nis_sum", 1, "1"),  # sum of the NIS of the accepted measurements so far
        ("nis_dof", 1, "1"),  # their degrees of freedom: nis_sum / nis_dof ~ 1 if consistent
    ],
)
"""The filter's status for logs: the ``filter_status`` port of an :class:`IntegratedNavigator`
(strapdown or platform)."""


def _slices(layout):
    S = dict(layout.slices)
    return S, {name: s.start for name, s in S.items() if s.stop - s.start == 1}


class IntegratedNavigator(LeafSystem):
    """The GPS/INS integration around an INS mechanization: the part the strapdown and the
    platform variants share (not a system to build alone: use :class:`IntegratedStrapdownNavigator`
    or :class:`lvnav.navigation.integrated_platform.IntegratedPlatformNavigator`).

    It owns the GPS inputs, the outputs, the discrete state (:attr:`state_layout`), the
    covariance step, the measurement updates of every scheme and the closed loop; a subclass
    supplies the mechanization of one sample (:meth:`_mechanize`) and the correction of its
    solution by the estimated errors (:meth:`_correct`). The filter's options (keyword
    arguments of the subclasses, SI units):

    - gate_probability: the chi-square gate of every update (0.9999);
    - covariance_period_s: the covariance time-update step, a whole multiple of the INS
      period (0.1 s);
    - clock0: None (tight: initialize the clock from the first epoch) or (c dt_r m, c ddt_r
      m/s); sigma_clock0_m, sigma_clock_drift0_m_s: the clock's initial sigmas with clock0;
    - ure_sigma_m, rate_sigma_floor_m_s: added in quadrature to the receiver's thermal-noise
      sigmas (tight): the white part of the range error (tropospheric residual, multipath
      above the pad) and of the rate error (0.5 m, 0.02 m/s);
    - correct_atmosphere: model the ionospheric and tropospheric delays and their rates (tight);
    - loose_r_factor: R of a fix = factor times its covariance (loose schemes, 1);
    - aggressive_r_factor: the uses n that share a fix's information (``loose_aggressive``:
      each update with the fix or its extrapolation has R times n); default the number of
      covariance steps per GPS period;
    - default_fix_sigmas: (m, m/s) per axis, for a fix that carries no covariance;
    - range_bias_channels: tight: range-bias states, one per receiver channel (12; 0: none,
      the signal-in-space error is then white in R);
    - sis_sigma_m, sis_time_s: tight: the 1-sigma (1 m) and correlation time (inf: a random
      constant) of each satellite's signal-in-space range error (ephemeris and clock: the
      receiver's ``EphemerisErrorSigmas`` give about 1 m);
    - iono_scale_sigma: tight: the 1-sigma of k_I, the broadcast ionosphere model's relative
      error (0.5: the Klobuchar model removes about half of the delay; 0: no k_I state);
    - fix_bias_sigma_m, fix_bias_time_s, fix_white_fraction: loose schemes: the fix's
      position-error states: None (default) takes their covariance from the first fix (module
      docstring), a number fixes their 1-sigma per axis (m; 0: no states); the correlation time
      tau and w, the white share of the fix's position variance: 400 s and 0.37, the fit of
      the receiver fix's own error on VV01 ascents (``benchmarks/fix_error_correlation.py``,
      seeds 101-130, away from the acceptance campaigns' 1-50: its normalized autocorrelation
      is 0.81 / 0.87 / 0.42 per L axis at 1 s and falls as exp(-t / tau), tau 294 to 554 s;
      pooled 0.37 and 407 s). The signal-in-space and ionospheric errors persist for hours,
      but the fix's share of them changes as the geometry turns and satellites come and go;
      the white part is the thermal noise and the receiver's constant-velocity lag.
    - g_sensitivity_sigma: strapdown: the 1-sigma of each gyro's drift per unit specific force
      along X_B, (rad/s) / (m/s^2) (0: no states; the uncoupled scheme carries them in its
      covariance only, as it estimates nothing). Three random-constant
      states k_g: the drift G_g f_B of the gyros is k_g f_x for a thrust along X_B (the other
      columns of G_g, times the small lateral specific force, are neglected); without them a
      thrust phase teaches the bias states b_g + k_g f_x, which is wrong by k_g f_x in the
      coasts that follow.
    """

    def __init__(self, onboard: OnboardModel, frame: LaunchFrame, scheme: str,
                 noise: ekf.ProcessNoise, P0, p0_L, v0_L, q0_LB, t0_s: float,
                 period_s: float, offset_s: float | None, gps_period_s: float, *,
                 ins_input: tuple[str, int], ins_fields: tuple = (), ins_state0=None,
                 platform: bool = False, gate_probability: float = 0.9999,
                 covariance_period_s: float = 0.1, clock0=None, sigma_clock0_m: float = 3.0e4,
                 sigma_clock_drift0_m_s: float = 30.0, ure_sigma_m: float = 0.5,
                 rate_sigma_floor_m_s: float = 0.02, correct_atmosphere: bool = True,
                 loose_r_factor: float = 1.0, aggressive_r_factor: float | None = None,
                 default_fix_sigmas=(10.0, 0.5), range_bias_channels: int = 12,
                 sis_sigma_m: float = 1.0, sis_time_s: float = math.inf,
                 iono_scale_sigma: float = 0.5, fix_bias_sigma_m: float | None = None,
                 fix_bias_time_s: float = 400.0, fix_white_fraction: float = 0.37,
                 g_sensitivity_sigma: float = 0.0):
        """
        Args:
            onboard: the onboard model (gravity g(X) of the mechanization).
            frame: the launch frame L (GPS geometry of the tight scheme).
            scheme: one of ``SCHEMES``.
            noise: the INS's process noise (:class:`ekf.ProcessNoise`); its accelerometer gain
                time is set to gps_period_s.
            P0: the initial covariance of the 15 INS error states (15, 15), or of the whole
                state; the clock and measurement-error states get their own sigmas.
            p0_L, v0_L, q0_LB: the INS solution at t0_s (m, m/s in L; attitude B to L).
            t0_s: the start time, s from lift-off (the sensor's first latch).
            period_s, offset_s: the sensor's sample period and first instant (default t0_s).
            gps_period_s: the GPS epoch period, s.
            ins_input: (name, size) of the sensor's input port.
            ins_fields, ins_state0: the mechanization's own state fields (name, size, unit)
                and their initial values ({name: value}).
            platform: the gyro-stabilized platform's error model (:mod:`ekf`).
            The rest: the filter's options (class docstring).
        """
        super().__init__()
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {scheme!r}")
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        n_cov = samples_per_cycle(period_s, covariance_period_s, "covariance_period_s")
        self._scheme = scheme
        self._onboard = onboard
        self._frame = frame
        self._period_s = float(period_s)
        self._n_cov = int(n_cov)
        self._platform = bool(platform)
        self._tight = scheme == "tight"
        self._n_core = ekf.N_TIGHT if self._tight else ekf.N_INS
        if not self._tight:
            noise = dataclasses.replace(noise, clock_bias_psd=0.0, clock_drift_psd=0.0)
        self._noise = dataclasses.replace(noise, accel_gain_time_s=float(gps_period_s))
        aug_T, aug_sigma = [], []
        self._iono = self._fix_bias = self._kg = None
        self._slots = 0
        if self._tight:
            if iono_scale_sigma > 0.0:
                self._iono = self._n_core
                aug_T.append(math.inf)
                aug_sigma.append(iono_scale_sigma)
            self._slots = int(range_bias_channels)
            aug_T += [sis_time_s] * self._slots
            aug_sigma += [sis_sigma_m] * self._slots
        elif scheme != "uncoupled" and (fix_bias_sigma_m is None or fix_bias_sigma_m > 0.0):
            self._fix_bias = self._n_core
            aug_T += [fix_bias_time_s] * 3
            # from the first fix: until then a prior as wide as a fix without covariance
            aug_sigma += [default_fix_sigmas[0] if fix_bias_sigma_m is None
                          else fix_bias_sigma_m] * 3
        self._bias_from_fix = self._fix_bias is not None and fix_bias_sigma_m is None
        if not 0.0 < fix_white_fraction <= 1.0:
            raise ValueError(f"fix_white_fraction must be in (0, 1], got {fix_white_fraction}")
        w = float(fix_white_fraction) if self._fix_bias is not None else 1.0
        self._white = w
        r = np.sqrt(np.array([w] * 3 + [1.0] * 3))
        self._R_white = np.outer(r, r)  # a fix's covariance times this: its white part
        if not platform and g_sensitivity_sigma > 0.0:  # uncoupled: in its covariance only
            self._kg = self._n_core + len(aug_T)
            aug_T += [math.inf] * 3
            aug_sigma += [float(g_sensitivity_sigma)] * 3
        self._aug_T = np.array(aug_T, dtype=float)
        self._aug_sigma = np.array(aug_sigma, dtype=float)
        self._bias0 = self._n_core + (0 if self._iono is None else 1)  # first range bias
        self._sis_white = 0.0 if self._slots else float(sis_sigma_m)
        self._n = self._n_core + self._aug_T.size
        self._layout = integrated_state_layout(self._n, self._slots, tuple(ins_fields))
        self._S, self._I = _slices(self._layout)
        self._gate = float(gate_probability)
        self._ure = float(ure_sigma_m)
        self._rate_floor = float(rate_sigma_floor_m_s)
        self._atmosphere = bool(correct_atmosphere)
        self._r_loose = float(loose_r_factor)
        self._fix_uses = (max(1.0, round(gps_period_s / covariance_period_s))
                        if aggressive_r_factor is None else float(aggressive_r_factor))
        # a fix is extrapolated over its own GPS period only: n - 1 pseudo-updates
        self._extrapolate_s = float(gps_period_s) - 0.5 * float(covariance_period_s)
        sp, sv = default_fix_sigmas
        self._R_default = np.diag([sp**2] * 3 + [sv**2] * 3)
        offset = float(t0_s) if offset_s is None else float(offset_s)

        n, nc = self._n, self._n_core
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
            Pa[nc:, nc:] = np.diag(self._aug_sigma**2)
            P = Pa
        if P.shape != (n, n):
            raise ValueError(f"P0 must be ({nc}, {nc}) or ({n}, {n}) for scheme {scheme!r}, "
                             f"got {P.shape}")
        Pfull = 0.5 * (P + P.T)

        q0 = np.asarray(q0_LB, dtype=float)
        q0 = q0 / np.linalg.norm(q0)
        s0 = self._layout.zeros()
        s0[self._I["t"]] = t0_s
        s0[self._S["p_L"]] = p0_L
        s0[self._S["v_L"]] = v0_L
        s0[self._S["q_LB"]] = q0
        s0[self._I["t_prev"]] = t0_s
        s0[self._S["p_prev_L"]] = p0_L
        s0[self._S["v_prev_L"]] = v0_L
        s0[self._S["P"]] = Pfull.ravel()
        s0[self._I["t_cov"]] = t0_s
        s0[self._S["q_cov_LB"]] = q0
        s0[self._I["t_gps"]] = -math.inf
        s0[self._I["nis_last"]] = math.nan
        s0[self._S["fix_bias_sigma_L"]] = (math.nan if self._bias_from_fix
                                         else self._aug_sigma[:3] if self._fix_bias is not None
                                         else 0.0)
        if self._tight and clock0 is not None:
            s0[self._S["x"].start + ekf.CLOCK] = clock0[0]
            s0[self._S["x"].start + ekf.CLOCK_DRIFT] = clock0[1]
            s0[self._I["clock_init"]] = 1.0
        for name, value in (ins_state0 or {}).items():
            s0[self._S[name]] = value
        self._s0 = s0

        self._ins_input = self.DeclareVectorInputPort(*ins_input)
        self._obs = self.DeclareAbstractInputPort(
            "gps_observables", AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
        self._sol = self.DeclareAbstractInputPort(
            "gps_solution", AbstractValue.Make(msg.NAV_INVALID))
        self._state = self.DeclareDiscreteState(s0)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareAbstractOutputPort(
            "nav_solution", lambda: AbstractValue.Make(msg.NAV_INVALID), self._calc_nav,
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("filter_status", FILTER_STATUS.size, self._calc_status,
                                     prerequisites_of_calc=ticket)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, offset, self._update)

    # -- accessors ------------------------------------------------------------------------

    @property
    def scheme(self) -> str:
        return self._scheme

    @property
    def n_states(self) -> int:
        """15, or 17 for the tight scheme."""
        return self._n

    @property
    def state_layout(self) -> msg.VectorLayout:
        """The layout of this navigator's discrete state (its filter's size and channels)."""
        return self._layout

    @property
    def samples_per_covariance_step(self) -> int:
        return self._n_cov

    def initial_state(self) -> np.ndarray:
        """The discrete state at t0_s (layout :attr:`state_layout`), a copy."""
        return self._s0.copy()

    def state_vector(self, context) -> np.ndarray:
        """This system's discrete state in ``context`` (layout :attr:`state_layout`), a copy."""
        return np.array(context.get_discrete_state(self._state).get_value())

    def covariance(self, context) -> np.ndarray:
        """The filter's covariance (n, n) in ``context``, a copy."""
        s = context.get_discrete_state(self._state).get_value()
        return np.array(s[self._S["P"]]).reshape(self._n, self._n)

    def bias_estimates(self, context) -> tuple[np.ndarray, np.ndarray]:
        """(b_a m/s^2, b_g rad/s) in B: the estimates fed back to the INS so far."""
        s = context.get_discrete_state(self._state).get_value()
        return np.array(s[self._S["b_a_B"]]), np.array(s[self._S["b_g_B"]])

    # -- the update ------------------------------------------------------------------------

    def _update(self, context, discrete_state):
        s = np.array(context.get_discrete_state(self._state).get_value())
        t = context.get_time()
        t_last = float(s[self._I["t"]])
        if t <= t_last:
            return EventStatus.DidNothing()  # the zero-length sample at the start instant
        h = t - t_last
        u = self._ins_input.Eval(context)
        p_old = s[self._S["p_L"]].copy()
        v_old = s[self._S["v_L"]].copy()
        dW = self._mechanize(s, t, t_last, h, u)
        # covariance-step accumulators
        W = s[self._S["dW_cov_L"]]
        Sg = s[self._S["dS_cov_L"]]
        for i in range(3):
            Sg[i] += (W[i] + 0.5 * dW[i]) * h
            W[i] += dW[i]
        s[self._I["n_cov"]] += 1.0
        s[self._I["t"]] = t
        s[self._I["samples"]] += 1.0
        s[self._I["t_prev"]] = t_last
        s[self._S["p_prev_L"]] = p_old
        s[self._S["v_prev_L"]] = v_old

        epoch = self._new_epoch(context, s, t, t_last, h)
        if s[self._I["n_cov"]] >= self._n_cov or (epoch is not None and s[self._I["n_cov"]] > 0):
            self._covariance_step(s, t, pseudo=epoch is None)
        if epoch is not None:
            self._measurement_update(s, t, *epoch)
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)
        return EventStatus.Succeeded()

    def _new_epoch(self, context, s, t, t_last, h):
        """(message, late) of a new GPS epoch to use at this sample, or None."""
        port = self._obs if self._tight else self._sol
        if not port.HasValue(context):
            return None
        m = port.Eval(context)
        t_m = m.t_s
        if not t_m > s[self._I["t_gps"]]:  # also rejects nan (no epoch yet)
            return None
        if not self._tight and not m.valid:
            return None  # an invalid solution is not an epoch to use; wait for a valid one
        s[self._I["t_gps"]] = t_m
        tol = 0.5 * h
        if abs(t_m - t) <= tol:
            return m, False
        if abs(t_m - t_last) <= tol:
            return m, True
        s[self._I["n_skipped"]] += 1.0
        return None

    def _covariance_step(self, s, t, pseudo: bool):
        n = self._n
        t_cov = float(s[self._I["t_cov"]])
        dt = t - t_cov
        W = s[self._S["dW_cov_L"]].copy()
        Sg = s[self._S["dS_cov_L"]].copy()
        q0 = s[self._S["q_cov_LB"]]
        q1 = s[self._S["q_LB"]].copy()
        R_mid = None
        if not self._platform:  # the strapdown's sensor axes: the attitude at mid-step
            qm = q0 + q1 if float(q0 @ q1) >= 0.0 else q1 - q0
            R_mid = quat_to_rotmat(qm / np.linalg.norm(qm))
        xs, Ps = self._S["x"], self._S["P"]
        x = s[xs][:n].copy()
        P = s[Ps].reshape(n, n)
        r_L = ekf.geocentric_L(self._frame, s[self._S["p_L"]])
        if n > self._n_core:
            sigma = self._aug_sigma
            if self._bias_from_fix and np.isfinite(s[self._S["fix_bias_sigma_L"]][0]):
                sigma = sigma.copy()
                b = self._fix_bias - self._n_core
                sigma[b:b + 3] = s[self._S["fix_bias_sigma_L"]]
            decay, q_aug = gauss_markov_step(dt, self._aug_T, sigma)
            coupling = None
            if self._kg is not None:  # d(phi)/dt = -R_LB dk_g f_x, f_x the step's mean
                f_x = float(R_mid[:, 0] @ W) / dt
                F_ca = np.zeros((self._n_core, 3))
                F_ca[ekf.PHI] = -R_mid * f_x
                coupling = (self._kg - self._n_core, F_ca)
            x, P = ekf.propagate_augmented(x, P, self._n_core, decay, q_aug, W / dt, R_mid, r_L,
                                           dt, self._noise, self._platform, coupling)
        else:
            x, P = ekf.propagate(x, P, W / dt, R_mid, r_L, dt, self._noise, self._platform)
        if (self._noise.accel_bias_time_s < math.inf
                or self._noise.gyro_bias_time_s < math.inf):
            b_a, b_g = ekf.propagate_bias_estimates(s[self._S["b_a_B"]], s[self._S["b_g_B"]], dt,
                                                    self._noise)
            s[self._S["b_a_B"]] = b_a
            s[self._S["b_g_B"]] = b_g
        self._store_filter(s, x, P)
        if self._scheme == "uncoupled":  # the attitude error's second-order term since the reset
            dS = s[self._S["dS_reset_L"]]
            dW = s[self._S["dW_reset_L"]]
            dS += dW * dt + Sg
            dW += W
            s[self._S["P_2nd"]] = ekf.second_order_attitude_moment(P[ekf.PHI, ekf.PHI], dS,
                                                                   dW).ravel()
        if (self._scheme == "loose_aggressive" and s[self._I["fix_valid"]] > 0.5
                and t - s[self._I["t_fix"]] > self._extrapolate_s):
            s[self._I["fix_valid"]] = 0.0  # no fix for too long: stop extrapolating the last
        if self._scheme == "loose_aggressive" and s[self._I["fix_valid"]] > 0.5:
            pf, vf, _ = _translational_step(tuple(s[self._S["p_fix_L"]].tolist()),
                                            tuple(s[self._S["v_fix_L"]].tolist()),
                                            tuple(W.tolist()), tuple(Sg.tolist()), dt, t_cov,
                                            self._onboard)
            s[self._S["p_fix_L"]] = pf
            s[self._S["v_fix_L"]] = vf
            if pseudo:
                R = s[self._S["R_fix"]].reshape(6, 6)
                res = ekf.update_loose(x, P, s[self._S["p_L"]], s[self._S["v_L"]],
                                       np.concatenate([pf, vf]), R, self._gate, self._fix_bias,
                                       self._fix_uses)
                if not res.rejected[0]:
                    s[self._I["n_pseudo"]] += 1.0
                self._store_filter(s, res.x, res.P)
                self._feedback(s)
        s[self._I["t_cov"]] = t
        s[self._I["n_cov"]] = 0.0
        s[self._S["dW_cov_L"]] = 0.0
        s[self._S["dS_cov_L"]] = 0.0
        s[self._S["q_cov_LB"]] = s[self._S["q_LB"]]

    def _store_filter(self, s, x, P):
        n = self._n
        xs = self._S["x"]
        s[xs.start:xs.start + n] = x
        s[self._S["P"]] = np.asarray(P).ravel()

    def _feedback(self, s):
        """The closed loop: the estimated errors correct the INS (:meth:`_correct`), the bias
        errors join the fed-back estimates, and those error states return to zero (the clock
        and measurement-error states are whole states and stay)."""
        S = self._S
        x = s[S["x"]].copy()
        self._correct(s, x[ekf.DP], x[ekf.DV], x[ekf.PHI])
        s[S["b_a_B"]] = s[S["b_a_B"]] + x[ekf.BA]
        s[S["b_g_B"]] = s[S["b_g_B"]] + x[ekf.BG]
        x[:ekf.N_INS] = 0.0
        if self._kg is not None:
            kg = slice(self._kg, self._kg + 3)
            s[S["k_g_B"]] = s[S["k_g_B"]] + x[kg]
            x[kg] = 0.0
        s[S["x"]] = x

    # -- the mechanization's hooks ------------------------------------------------------

    def _mechanize(self, s, t, t_last, h, u):
        """Advance the INS by one sample of length h ending at t with the sensor's input u
        (compensated by the fed-back bias estimates): update p_L, v_L, q_LB, w_IB_B and the
        mechanization's own fields in s; return the sample's specific-force velocity
        increment in L (m/s, 3 floats) for the covariance step."""
        raise NotImplementedError

    def _correct(self, s, dp_L, dv_L, phi_L):
        """Correct the INS solution in s by the estimated errors (truth minus estimate):
        position dp_L (m), velocity dv_L (m/s), attitude (or platform drift) phi_L (rad)."""
        raise NotImplementedError

    def _measurement_update(self, s, t, m, late: bool):
        n = self._n
        x = s[self._S["x"]][:n].copy()
        P = s[self._S["P"]].reshape(n, n).copy()
        p_now = s[self._S["p_L"]].copy()
        v_now = s[self._S["v_L"]].copy()
        p_ref = s[self._S["p_prev_L"]].copy() if late else p_now
        v_ref = s[self._S["v_prev_L"]].copy() if late else v_now
        s[self._I["n_epochs"]] += 1.0
        if self._tight:
            self._tight_update(s, m, x, P, p_ref, v_ref)
            return
        z = np.concatenate([m.p_L, m.v_L])
        R = (self._R_default if m.covariance is None else np.asarray(m.covariance))
        R = R * self._r_loose
        if self._fix_bias is not None:
            if self._bias_from_fix:
                if not np.isfinite(s[self._S["fix_bias_sigma_L"]][0]):
                    self._seed_fix_bias(s, x, P, R[:3, :3])
                # the states' stationary level follows the fix's slow variance: they relax
                # towards it over the correlation time as the receiver's geometry changes
                s[self._S["fix_bias_sigma_L"]] = np.sqrt((1.0 - self._white)
                                                         * np.diag(R[:3, :3]))
            R = R * self._R_white
        if self._scheme == "uncoupled":
            y = z - np.concatenate([p_ref, v_ref])
            P_pv = P[:6, :6] + s[self._S["P_2nd"]].reshape(6, 6)
            s[self._I["nis_last"]] = float(y @ np.linalg.solve(P_pv + R, y))
            # carry a late fix forward by the INS's own increment over the sample
            pz = m.p_L + (p_now - p_ref)
            vz = m.v_L + (v_now - v_ref)
            p, v, P = ekf.reset_uncoupled(pz, vz, P, R)
            self._correct(s, p - p_now, v - v_now, np.zeros(3))
            x[:6] = 0.0
            self._store_filter(s, x, P)
            s[self._S["dS_reset_L"]] = 0.0
            s[self._S["dW_reset_L"]] = 0.0
            s[self._S["P_2nd"]] = 0.0
            s[self._I["n_used"]] += 1.0
            return
        uses = self._fix_uses if self._scheme == "loose_aggressive" else 1.0
        res = ekf.update_loose(x, P, p_ref, v_ref, z, R, self._gate, self._fix_bias, uses)
        s[self._I["nis_last"]] = float(res.nis[0])
        self._add_nis(s, res)
        s[self._I["n_used"]] += res.n_accepted
        s[self._I["n_rejected"]] += res.n_rejected
        self._store_filter(s, res.x, res.P)
        if self._scheme == "loose_aggressive" and not res.rejected[0]:
            s[self._I["fix_valid"]] = 1.0  # a gated-out fix is not extrapolated either
            s[self._I["t_fix"]] = t
            s[self._S["p_fix_L"]] = m.p_L + (p_now - p_ref)
            s[self._S["v_fix_L"]] = m.v_L + (v_now - v_ref)
            s[self._S["R_fix"]] = R.ravel()
        self._feedback(s)

    def _seed_fix_bias(self, s, x, P, P_fix_pp):
        """The first fix: the fix-error states take (1 - w) of its position covariance, with
        no correlation to the rest (in place in s, x and P); later fixes only move their
        stationary level (``_measurement_update``)."""
        b = slice(self._fix_bias, self._fix_bias + 3)
        Pb = (1.0 - self._white) * np.asarray(P_fix_pp, dtype=float)
        x[b] = 0.0
        P[b, :] = 0.0
        P[:, b] = 0.0
        P[b, b] = 0.5 * (Pb + Pb.T)
        s[self._S["fix_bias_sigma_L"]] = np.sqrt(np.diag(Pb))

    def _tight_update(self, s, obs, x, P, p_ref, v_ref):
        k = len(obs)
        if k == 0:
            return
        frame = self._frame
        sats = (obs.sat_p_E, obs.sat_v_E, obs.sat_clock_s, obs.sat_clock_drift)
        corr = corr_rate = None
        iono = iono_rate = np.zeros(k)
        if self._atmosphere:
            p_I = frame.p_I_from_L(p_ref)
            p_E = frame.p_E_from_I(p_I, obs.t_s)
            v_E = frame.v_E_from_I(p_I, frame.v_I_from_L(v_ref), obs.t_s)
            iono, tropo = atmospheric_corrections(obs, p_E)
            iono_rate, tropo_rate = atmospheric_rates(obs, p_E, v_E)
            corr = iono + tropo
            corr_rate = tropo_rate - iono_rate
        rho = np.asarray(obs.pseudorange_m, dtype=float)
        rate = np.asarray(obs.pseudorange_rate_m_s, dtype=float)
        if s[self._I["clock_init"]] < 0.5:
            rc = rho if corr is None else rho - corr
            c, d = ekf.clock_from_pseudoranges(frame, obs.t_s, p_ref, v_ref, rc, rate, *sats)
            x[ekf.CLOCK], x[ekf.CLOCK_DRIFT] = c, d
            # the median residual's error is the INS error along the lines of sight plus noise
            P[15:17, :] = 0.0
            P[:, 15:17] = 0.0
            P[ekf.CLOCK, ekf.CLOCK] = float(np.trace(P[:3, :3])) + 25.0 + self._ure**2
            P[ekf.CLOCK_DRIFT, ekf.CLOCK_DRIFT] = float(np.trace(P[3:6, 3:6])) + 1.0
            s[self._I["clock_init"]] = 1.0
        # the measurement-error states' columns: k_I (the modelled delay, and minus its rate
        # on the rates), then each satellite's range bias (ranges only)
        H_extra = np.zeros((2 * k, self._n - ekf.N_TIGHT))
        if self._iono is not None:
            H_extra[:k, 0] = iono
            H_extra[k:, 0] = -iono_rate
        channel = self._assign_channels(s, obs.prn, x, P)
        have = channel >= 0
        H_extra[np.flatnonzero(have), self._bias0 - ekf.N_TIGHT + channel[have]] = 1.0
        var_p = (np.asarray(obs.sigma_pseudorange_m, dtype=float) ** 2 + self._ure**2
                 + np.where(have, 0.0, self._sis_white**2))
        s_d = np.sqrt(np.asarray(obs.sigma_rate_m_s, dtype=float) ** 2 + self._rate_floor**2)
        res = ekf.update_tight(x, P, frame, obs.t_s, p_ref, v_ref, rho, rate, *sats,
                               np.sqrt(var_p), s_d, self._gate, corr, corr_rate, H_extra)
        s[self._I["nis_last"]] = float(np.mean(res.nis))
        self._add_nis(s, res)
        s[self._I["n_used"]] += res.n_accepted
        s[self._I["n_rejected"]] += res.n_rejected
        self._store_filter(s, res.x, res.P)
        self._feedback(s)

    def _add_nis(self, s, res):
        """Accumulate the block NIS y^T S^-1 y of the accepted measurements of one update."""
        keep = ~res.rejected if res.rejected.size == res.innovation.size else (
            np.repeat(~res.rejected, res.innovation.size // res.rejected.size))
        if not np.any(keep):
            return
        y = res.innovation[keep]
        S = res.S[np.ix_(keep, keep)]
        s[self._I["nis_sum"]] += float(y @ np.linalg.solve(S, y))
        s[self._I["nis_dof"]] += float(y.size)

    def _assign_channels(self, s, prns, x, P):
        """The range-bias channel of each satellite (-1: none), in place in s, x and P.

        A satellite keeps its channel while it is tracked; a new one takes a channel whose
        satellite is no longer tracked (the first free), whose state restarts from zero with
        its prior variance and no correlation (a new satellite's error is independent).
        """
        prns = np.asarray(prns, dtype=int)
        channel = np.full(prns.size, -1)
        if self._slots == 0:
            return channel
        sl = self._S["slot_prn"]
        slot_prn = s[sl].astype(int)
        tracked = set(prns.tolist())
        for i, prn in enumerate(prns):
            hit = np.flatnonzero(slot_prn == prn)
            if hit.size:
                channel[i] = hit[0]
        for i in np.flatnonzero(channel < 0):
            free = [j for j in range(self._slots)
                    if slot_prn[j] not in tracked or slot_prn[j] == 0]
            if not free:
                break
            j = free[0]
            slot_prn[j] = prns[i]
            channel[i] = j
            idx = self._bias0 + j
            x[idx] = 0.0
            P[idx, :] = 0.0
            P[:, idx] = 0.0
            P[idx, idx] = self._aug_sigma[idx - self._n_core] ** 2
        s[sl] = slot_prn
        return channel

    # -- outputs ---------------------------------------------------------------------------

    def _calc_nav(self, context, output):
        s = context.get_discrete_state(self._state).get_value()
        S = self._S
        P = s[S["P"]].reshape(self._n, self._n)[:6, :6] + s[S["P_2nd"]].reshape(6, 6)
        output.set_value(msg.NavSolution.make(
            s[self._I["t"]], s[S["p_L"]], s[S["v_L"]], s[S["q_LB"]], s[S["w_IB_B"]],
            source=self._scheme, covariance=P))

    def _calc_status(self, context, output):
        s = context.get_discrete_state(self._state).get_value()
        Pf = s[self._S["P"]]
        d = np.sqrt(np.maximum(Pf[:6 * (self._n + 1):self._n + 1]
                               + s[self._S["P_2nd"]].reshape(6, 6).diagonal(), 0.0))
        xs = self._S["x"].start
        clock = ((s[xs + ekf.CLOCK], s[xs + ekf.CLOCK_DRIFT])
                 if self._tight and s[self._I["clock_init"]] > 0.5 else (math.nan, math.nan))
        out = np.empty(FILTER_STATUS.size)
        out[0] = s[self._I["t"]]
        out[1] = s[self._I["n_used"]]
        out[2] = s[self._I["n_rejected"]]
        out[3] = s[self._I["nis_last"]]
        out[4:10] = d
        out[10] = s[self._I["n_epochs"]]
        out[11] = s[self._I["n_pseudo"]]
        out[12:14] = clock
        out[14] = s[self._I["nis_sum"]]
        out[15] = s[self._I["nis_dof"]]
        output.SetFromVector(out)



class IntegratedStrapdownNavigator(IntegratedNavigator):
    """SINS mechanization with GPS/INS integration (uncoupled, loose, aggressive, tight).

    .. pydrake_system::

        name: IntegratedStrapdownNavigator
        input_ports:
        - imu_measurement
        - gps_observables
        - gps_solution
        output_ports:
        - nav_solution
        - filter_status

    Ports (contracts in :mod:`lvnav.messages`):
        imu_measurement: ``IMU_INCREMENTS`` (6): the StrapdownImu's last sample, dv_S (m/s)
            and dtheta_S (rad), used as dv_B, dtheta_B (S = B nominal).
        gps_observables: abstract ``GpsObservables`` of the ``GpsReceiver`` (E frame; epoch
            t_s in s from lift-off). Read by ``"tight"`` only.
        gps_solution: abstract ``NavSolution`` in L with the 6x6 covariance of (p_L m, v_L
            m/s), from :func:`lvnav.navigation.gps_solution_L.gps_solution_in_L` (the
            ``GpsSolutionInL`` adapter). Read by ``"uncoupled"``, ``"loose"`` and
            ``"loose_aggressive"``; an invalid solution is ignored.
        nav_solution: abstract ``NavSolution`` at the time of the last consumed IMU sample:
            p_L (m), v_L (m/s, inertial) in L, q_LB, w_IB_B (rad/s, bias-compensated),
            ``source`` = the scheme's name, ``covariance`` = the filter's 6x6 (p_L, v_L) block.
            Computed from the discrete state only: no direct feedthrough, no algebraic loop.
        filter_status: ``FILTER_STATUS`` vector, from the state only.

    Unused or unconnected GPS inputs: each GPS input is read only when the scheme uses it and
    only if it has a value (``InputPort.HasValue``): an unconnected input leaves the navigator
    a free INS (with the filter's covariance growing). Connect the scheme's input.

    Timing contract (DESIGN section 10): one periodic *discrete* update with the IMU's period
    and offset, reading the IMU's fresh sample (the IMU's update is unrestricted), each sample
    once (the state keeps the time of the last; an event at or before it is skipped, and the
    sample's length is the time since it), as :class:`StrapdownNavigator` does. Per sample:

    1. increments compensated by the bias estimates (:func:`ekf.compensate_increments`; the
       uncoupled scheme estimates no bias, so its increments stay raw), the
       strapdown step (attitude with coning, velocity increment with sculling, trapezoidal
       translational step with the onboard gravity at the midpoint);
    2. every ``N = covariance_period_s / period_s`` samples the covariance time update over the
       step, with its mean specific force in L (sum of dv_L / step) and the attitude at the
       step's midpoint (:func:`ekf.propagate`); a GPS epoch first closes the running step, so
       the update always meets a covariance at its own time;
    3. when the GPS input carries an epoch newer than the last consumed (``t_s`` greater than
       it) and ``t_s`` is this sample's time within half an IMU period (a receiver with an
       unrestricted update at the same instants, like ``GpsReceiver``, or the test sources),
       the innovation is formed against the INS solution now; when ``t_s`` is the *previous*
       sample's time (a producer with a discrete update, such as ``GpsNavigator`` behind
       ``GpsSolutionInL``, is read one IMU sample late), against the INS solution saved at the
       previous sample, and the correction is applied now (the error state's change over one
       sample, dv h, is neglected; the uncoupled reset carries the fix forward by the INS's own
       increment). Any other new epoch is counted (``n_skipped``) and ignored. Then the closed-
       loop feedback (:meth:`IntegratedNavigator._feedback`, as :func:`ekf.feedback`).

    The filter's options (keyword arguments) are those of :class:`IntegratedNavigator`.

    Assumptions and limitations: S = B, no lever arm between the IMU and the antenna; the
    error model of :mod:`lvnav.navigation.ekf` plus three states of the gyros' g-sensitivity
    to the thrust axis (``g_sensitivity_sigma``, default the gyro grade's; the sample's gyro
    increment is compensated by b_g h + k_g dv_x); no scale-factor or misalignment states (the
    accelerometers' gain errors enter Q through the specific force, the gyros' are not
    covered); J2 neglected in the error
    dynamics' gravity gradient; the mechanization at every IMU sample (no 1 Hz option); no
    pad vertical aiding (a long pad hold without GPS diverges vertically); an epoch off the
    IMU grid by more than half a period is ignored.

    Paper: section II (the integration schemes: uncoupled, loosely coupled with the receiver's
    filter in cascade, its "aggressive" variant, tightly coupled on pseudoranges and
    pseudorange rates); section III (the SINS algorithm).
    """

    def __init__(self, onboard: OnboardModel, frame: LaunchFrame, scheme: str,
                 accel: AccelerometerGrade, gyro: GyroGrade, p0_L, v0_L, q0_LB, t0_s: float,
                 period_s: float = 0.01, offset_s: float | None = None,
                 gps_period_s: float = 1.0, *, sigma_p0_m: float = 10.0,
                 sigma_v0_m_s: float = 0.1, sigma_phi0_rad=1e-3, P0=None,
                 bias_model: str = "random_constant", clock_allan=ekf.TCXO_ALLAN, **options):
        """
        Args:
            onboard: the onboard model (gravity g(X) of the mechanization).
            frame: the launch frame L (GPS geometry of the tight scheme).
            scheme: one of ``SCHEMES``.
            accel, gyro: the IMU's grades: the filter's process noise
                (:meth:`ekf.ProcessNoise.from_grades`) and its initial bias sigmas
                (:func:`ekf.bias_sigmas`).
            p0_L, v0_L, q0_LB: the INS solution at t0_s (m, m/s in L; attitude B to L).
            t0_s: the start time, s from lift-off (the IMU's first latch).
            period_s, offset_s: the IMU's sample period and first instant (default t0_s), s.
            gps_period_s: the GPS epoch period, s.
            sigma_p0_m, sigma_v0_m_s, sigma_phi0_rad: initial 1-sigma of the position (m),
                velocity (m/s) and attitude (rad, scalar or per axis in L) errors; ignored
                with P0.
            P0: an initial covariance of the 15 INS error states, or of the whole state.
            bias_model: "random_constant" or "gauss_markov" (:meth:`ProcessNoise.from_grades`).
            clock_allan: (h0, h_-2) of the receiver's oscillator (tight: clock process noise).
            options: the filter's options (:class:`IntegratedNavigator`);
                ``g_sensitivity_sigma`` defaults to the gyro grade's.
        """
        if P0 is None:
            sb_a, sb_g = ekf.bias_sigmas(accel, gyro)
            P0 = ekf.initial_covariance(sigma_p0_m, sigma_v0_m_s, sigma_phi0_rad, sb_a, sb_g)
        noise = ekf.ProcessNoise.from_grades(accel, gyro, bias_model, clock=clock_allan)
        options.setdefault("g_sensitivity_sigma", gyro.g_sensitivity_si)
        super().__init__(onboard, frame, scheme, noise, P0, p0_L, v0_L, q0_LB, t0_s, period_s,
                         offset_s, gps_period_s, ins_input=("imu_measurement",
                                                            msg.IMU_INCREMENTS.size),
                         ins_fields=STRAPDOWN_FIELDS, **options)

    def _mechanize(self, s, t, t_last, h, u):
        S = self._S
        ba = s[S["b_a_B"]]
        bg = s[S["b_g_B"]]
        dv = (float(u[0] - ba[0] * h), float(u[1] - ba[1] * h), float(u[2] - ba[2] * h))
        kg = s[S["k_g_B"]]  # the g-sensitive drift over the sample: k_g dv_x
        dth = (float(u[3] - bg[0] * h - kg[0] * dv[0]), float(u[4] - bg[1] * h - kg[1] * dv[0]),
               float(u[5] - bg[2] * h - kg[2] * dv[0]))
        q = tuple(s[S["q_LB"]].tolist())
        dv_prev = tuple(s[S["dv_prev_B"]].tolist())
        dth_prev = tuple(s[S["dtheta_prev_B"]].tolist())
        dW = _velocity_increment_L(q, dv, dth, dv_prev, dth_prev)
        hh = 0.5 * h
        p, v, _ = _translational_step(tuple(s[S["p_L"]].tolist()), tuple(s[S["v_L"]].tolist()),
                                      dW, (dW[0] * hh, dW[1] * hh, dW[2] * hh), h, t_last,
                                      self._onboard)
        s[S["p_L"]] = p
        s[S["v_L"]] = v
        s[S["q_LB"]] = _attitude_update(q, dth, dth_prev)
        s[S["w_IB_B"]] = (dth[0] / h, dth[1] / h, dth[2] / h)
        s[S["dv_prev_B"]] = dv
        s[S["dtheta_prev_B"]] = dth
        return dW

    def _correct(self, s, dp_L, dv_L, phi_L):
        S = self._S
        s[S["p_L"]] = s[S["p_L"]] + dp_L
        s[S["v_L"]] = s[S["v_L"]] + dv_L
        q = quat_multiply(quat_from_rotation_vector(phi_L), s[S["q_LB"]])
        s[S["q_LB"]] = q / np.linalg.norm(q)



__all__ = ["FILTER_STATUS", "SCHEMES", "STRAPDOWN_FIELDS",
           "IntegratedNavigator", "IntegratedStrapdownNavigator", "integrated_state_layout"]
