"""The integrated navigators: an INS mechanization and the GPS/INS integration filter in one
system (seed paper, section II: uncoupled, loosely coupled, "aggressive" loosely coupled and
tightly coupled integration).

:class:`IntegratedNavigator` is a thin ``LeafSystem`` over the plain
:class:`lvnav.navigation.integration_filter.IntegrationFilter`, which holds every scheme's
algorithm (its module docstring describes them): the system declares the ports, keeps the
filter's typed state, and at each sensor sample hands the filter the sample and the GPS input.
:class:`IntegratedStrapdownNavigator` flies it around the strapdown mechanization,
:class:`lvnav.navigation.integrated_platform.IntegratedPlatformNavigator` around the
gyro-stabilized platform's.

The state is Drake *discrete* state, one vector read and written through the filter's typed
view (:meth:`IntegrationFilter.State`: ``st.P`` is the covariance as an (n, n) array, ``st.t`` a
float; nothing is addressed by string or slice). It is not abstract state because Drake lets
only unrestricted updates write abstract state, and an unrestricted update at an instant reads
the sensors' outputs from before that instant: the navigator would integrate each IMU sample
one period late (DESIGN section 10, "Drake runs all unrestricted updates, then all discrete
updates"). A context copied and re-run gives the same answer bit for bit.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from lvnav import messages as msg
from lvnav.frames import LaunchFrame
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.navigation import ekf
from lvnav.navigation.filter_health import ALARMS
from lvnav.navigation.integration_filter import SCHEMES, IntegrationFilter
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.strapdown import StrapdownMechanization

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
        ("aided_s", 1, "s"),  # GPS periods of the epochs with a measurement accepted, total
        ("alarms", 1, "1"),  # the health alarms active (bit k: filter_health.ALARMS[k])
        *((f"t_alarm_{name}", 1, "s") for name in ALARMS),  # each first raised (inf: never)
    ],
)
"""The filter's status for logs: the ``filter_status`` port of an :class:`IntegratedNavigator`
(strapdown or platform)."""


class IntegratedNavigator(LeafSystem):
    """The GPS/INS integration around an INS mechanization: the system the strapdown and the
    platform variants share (not a system to build alone: use :class:`IntegratedStrapdownNavigator`
    or :class:`lvnav.navigation.integrated_platform.IntegratedPlatformNavigator`).

    It declares the sensor input (``ins_input``), the GPS inputs ``gps_observables`` and
    ``gps_solution``, the outputs ``nav_solution`` and ``filter_status``, the discrete state
    (:attr:`state_layout`) and one periodic discrete update at the sensor's period and offset,
    in which the :class:`IntegrationFilter` consumes the sample. The filter's options (keyword
    arguments of the subclasses, SI units; :class:`lvnav.navigation.filter_config.FilterConfig`
    in a scenario):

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
    - iono_scale_height_m: tight: k_I is a Gauss-Markov process in height, decorrelating
      over this climb (its correlation time H / |v_up|; inf: a random constant);
    - iono_ray_sigma, iono_ray_states: tight: each ray's share of the broadcast ionosphere's
      error beside the common k_I, this fraction of its modelled delay: white in R (0: none),
      or with iono_ray_states one state per channel (the ray's own k_I, decorrelating as k_I
      does, its column the ray's modelled delay and minus its rate);
    - tropo_scale_sigma: tight: k_T, the troposphere model's relative error common to every
      ray (its columns the modelled delays and their rates; 0: no state);
    - tropo_model_sigma: tight: each ray's own share of it, white in R, times its delay;
    - iono_rate_sigma, tropo_rate_sigma: tight: white rate errors, these fractions of the
      modelled delays' rates (the slopes of the models' height profiles, which the climb
      turns into rates);
    - multipath_zenith_sigma_m, multipath_horizon_sigma_m, multipath_elevation_scale_deg:
      tight: the airframe's multipath a + b exp(-el / scale) (RTCA DO-229's airborne model:
      0.13, 0.53 m, 10 deg), white, beside ure_sigma_m (0, 0: none);
    - elevation_mask_deg: tight: the satellites below this elevation at the estimated
      position are not used (0: none below the local horizontal, the domain of the broadcast
      ionosphere model; from altitude the rays below it graze the F layer; -90: all);
    - accel_gain_time_s: every scheme: the accelerometers' scale-factor and misalignment
      errors, process noise and no states, act as one constant acceleration error over this
      time (5 s, while the bias states learn f x SF; None: the GPS period);
    - gain_bias_kick: strapdown: the accelerometer bias states' variance grows by
      (sigma_gain |df|)^2 when the covariance step's specific force in B changes by df
      (their estimate holds the gain errors' share of the last thrust, wrong after a burnout
      or an ignition);
    - tropo_mask_deg, tropo_mask_height_m: tight: below this estimated height the mask is at
      least tropo_mask_deg (the low rays of the troposphere, where the mapping functions
      part; -90, 0: none);
    - health: every scheme: the thresholds of the filter's health monitor
      (:class:`lvnav.navigation.filter_config.FilterHealthConfig`,
      :mod:`lvnav.navigation.filter_health`), whose alarms ``filter_status`` reports;
    The defaults are the designed values of the scenario's ``filter`` section
    (:class:`lvnav.navigation.filter_config.FilterConfig`, whose comments in
    ``scenarios/vv01_lares.yaml`` give each one's reasoning); the neutral values switch each
    margin off.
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

    def __init__(self, onboard: OnboardModel, frame: LaunchFrame, scheme: str, mechanization,
                 noise: ekf.ProcessNoise, P0, p0_L, v0_L, q0_LB, t0_s: float,
                 period_s: float, offset_s: float | None, gps_period_s: float, *,
                 ins_input: tuple[str, int], **options):
        """
        Args:
            onboard: the onboard model (gravity g(X) of the mechanization).
            frame: the launch frame L (GPS geometry of the tight scheme).
            scheme: one of ``SCHEMES``.
            mechanization: the INS algorithm on one sample (``StrapdownMechanization``, ...).
            noise: the INS's process noise (:class:`ekf.ProcessNoise`).
            P0: the initial covariance of the 15 INS error states (15, 15), or of the whole
                state; the clock and measurement-error states get their own sigmas.
            p0_L, v0_L, q0_LB: the INS solution at t0_s (m, m/s in L; attitude B to L).
            t0_s: the start time, s from lift-off (the sensor's first latch).
            period_s, offset_s: the sensor's sample period and first instant (default t0_s).
            gps_period_s: the GPS epoch period, s.
            ins_input: (name, size) of the sensor's input port.
            options: the filter's options (class docstring).
        """
        super().__init__()
        self._filter = IntegrationFilter(onboard, frame, scheme, mechanization, noise, P0,
                                         period_s, gps_period_s, **options)
        self._scheme = scheme
        st0 = self._filter.initial_state(t0_s, p0_L, v0_L, q0_LB)
        self._s0 = st0.vector
        offset = float(t0_s) if offset_s is None else float(offset_s)

        self._ins_input = self.DeclareVectorInputPort(*ins_input)
        self._obs = self.DeclareAbstractInputPort(
            "gps_observables", AbstractValue.Make(msg.GPS_OBSERVABLES_NONE))
        self._sol = self.DeclareAbstractInputPort(
            "gps_solution", AbstractValue.Make(msg.NAV_INVALID))
        self._gps = self._obs if self._filter.scheme.measurement == "observables" else self._sol
        self._state = self.DeclareDiscreteState(self._s0)
        ticket = {self.discrete_state_ticket(self._state)}
        self.DeclareAbstractOutputPort(
            "nav_solution", lambda: AbstractValue.Make(msg.NAV_INVALID), self._calc_nav,
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("filter_status", FILTER_STATUS.size, self._calc_status,
                                     prerequisites_of_calc=ticket)
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, offset, self._update)

    # -- accessors ------------------------------------------------------------------------

    @property
    def filter(self) -> IntegrationFilter:
        """The plain filter this system flies."""
        return self._filter

    @property
    def scheme(self) -> str:
        return self._scheme

    @property
    def n_states(self) -> int:
        """The error state's size: 15, or 17 for the tight scheme, plus the augmented states."""
        return self._filter.n

    @property
    def state_layout(self) -> msg.VectorLayout:
        """The layout of this navigator's discrete state (its filter's size and channels)."""
        return self._filter.layout

    @property
    def samples_per_covariance_step(self) -> int:
        return self._filter.n_cov

    def initial_state(self) -> np.ndarray:
        """The discrete state at t0_s (layout :attr:`state_layout`), a copy."""
        return self._s0.copy()

    def state_vector(self, context) -> np.ndarray:
        """This system's discrete state in ``context`` (layout :attr:`state_layout`), a copy."""
        return np.array(context.get_discrete_state(self._state).get_value())

    def state(self, context):
        """This system's state in ``context`` as the filter's typed view of a copy."""
        return self._filter.State(self.state_vector(context))

    def covariance(self, context) -> np.ndarray:
        """The filter's covariance (n, n) in ``context``, a copy."""
        return self.state(context).P.copy()

    def bias_estimates(self, context) -> tuple[np.ndarray, np.ndarray]:
        """(b_a m/s^2, b_g rad/s) in B: the estimates fed back to the INS so far."""
        st = self.state(context)
        return st.b_a_B.copy(), st.b_g_B.copy()

    # -- the update and the outputs --------------------------------------------------------

    def _update(self, context, discrete_state):
        st = self._filter.State(np.array(context.get_discrete_state(self._state).get_value()))
        m = self._gps.Eval(context) if self._gps.HasValue(context) else None
        if not self._filter.sample(st, self._ins_input.Eval(context), context.get_time(), m):
            return EventStatus.DidNothing()  # the zero-length sample at the start instant
        discrete_state.get_mutable_vector(self._state).SetFromVector(st.vector)
        return EventStatus.Succeeded()

    def _view(self, context):
        return self._filter.State(context.get_discrete_state(self._state).get_value())

    def _calc_nav(self, context, output):
        st = self._view(context)
        output.set_value(msg.NavSolution.make(
            st.t, st.p_L, st.v_L, st.q_LB, st.w_IB_B, source=self._scheme,
            covariance=self._filter.covariance_L(st)))

    def _calc_status(self, context, output):
        st = self._view(context)
        scheme = self._filter.scheme
        d = np.sqrt(np.maximum(np.diag(self._filter.covariance_L(st)), 0.0))
        out = np.empty(FILTER_STATUS.size)
        out[0] = st.t
        out[1] = st.n_used
        out[2] = st.n_rejected
        out[3] = st.nis_last
        out[4:10] = d
        out[10] = st.n_epochs
        out[11] = scheme.pseudo_updates(st)
        out[12:14] = scheme.clock(st)
        out[14] = st.nis_sum
        out[15] = st.nis_dof
        out[16] = st.aided_s
        monitor = self._filter.monitor
        out[17] = monitor.active(st.health)
        out[18:18 + len(ALARMS)] = monitor.first_times(st.health)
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
       uncoupled scheme estimates no bias, so its increments stay raw), the strapdown step of
       :class:`lvnav.navigation.strapdown.StrapdownMechanization` (attitude with coning,
       velocity increment with sculling, trapezoidal translational step with the onboard
       gravity at the midpoint), the same step the free :class:`StrapdownNavigator` flies;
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
       loop feedback (:meth:`IntegrationFilter.feedback`, :func:`ekf.feedback`).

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
        super().__init__(onboard, frame, scheme, StrapdownMechanization(onboard), noise, P0,
                         p0_L, v0_L, q0_LB, t0_s, period_s, offset_s, gps_period_s,
                         ins_input=("imu_measurement", msg.IMU_INCREMENTS.size), **options)


__all__ = ["FILTER_STATUS", "SCHEMES", "IntegratedNavigator", "IntegratedStrapdownNavigator"]
