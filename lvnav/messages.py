"""The port contracts of the diagram, written once (DESIGN section 4).

Producers and consumers import these layouts, not each other. Fixed-size numeric signals are
vector ports whose element names come from a :class:`VectorLayout` (a thin wrapper over Drake's
``namedview``), so loggers and plots can label them; structured values travel on abstract ports
as frozen dataclasses.

Every field carries its unit and frame in its name or in the layout's ``units``.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.common.containers import namedview


class VectorLayout:
    """Named element layout of a vector port.

    Args:
        name: the layout's name (used for the namedview class).
        groups: ordered ``(group, size, unit)`` triples; a group of size 1 is one element named
            ``group``, a larger group gives elements ``group_0 ... group_{n-1}`` and a slice
            attribute ``layout.<group>`` for array access.
    """

    def __init__(self, name: str, groups: list[tuple[str, int, str]]):
        self.name = name
        self.fields: list[str] = []
        self.units: list[str] = []
        self.slices: dict[str, slice] = {}
        for group, size, unit in groups:
            start = len(self.fields)
            if size == 1:
                self.fields.append(group)
            else:
                self.fields.extend(f"{group}_{i}" for i in range(size))
            self.units.extend([unit] * size)
            self.slices[group] = slice(start, start + size)
        self.size = len(self.fields)
        self.view = namedview(name, self.fields)

    def __getattr__(self, group: str) -> slice:
        try:
            return self.__dict__["slices"][group]
        except KeyError:
            raise AttributeError(group) from None

    def index(self, group: str) -> int:
        """The index of a one-element group."""
        s = self.slices[group]
        if s.stop - s.start != 1:
            raise KeyError(f"{group} has {s.stop - s.start} elements")
        return s.start

    def zeros(self) -> np.ndarray:
        return np.zeros(self.size)

    def typed(self, shapes: dict[str, tuple[int, ...]] | None = None) -> type:
        """A class of typed views over vectors of this layout (:class:`StateView`).

        Each group is an attribute: a one-element group reads as a float and assigns its
        element; a larger group reads as a writable numpy view of its elements, reshaped to
        ``shapes[group]`` when given (a covariance as (n, n)), and assigns them all.
        """
        shapes = dict(shapes or {})
        attrs = {"__slots__": (), "layout": self}
        for group, s in self.slices.items():
            if group in shapes:
                attrs[group] = property(_matrix_get(s, shapes[group]), _block_set(s))
            elif s.stop - s.start == 1:
                attrs[group] = property(_scalar_get(s.start), _scalar_set(s.start))
            else:
                attrs[group] = property(_block_get(s), _block_set(s))
        return type(f"{self.name}View", (StateView,), attrs)


class StateView:
    """Named, typed access to the elements of one state vector (DESIGN section 4).

    A system whose discrete state is one vector reads and writes it through a view of its
    layout (:meth:`VectorLayout.typed`): ``st.P`` is the covariance as an (n, n) view, ``st.t``
    a float, and nothing is addressed by string or slice. The view wraps ``vector`` without
    copying it: ``st.vector`` is what goes back into the context.
    """

    __slots__ = ("vector",)
    layout: VectorLayout

    def __init__(self, vector: np.ndarray):
        self.vector = vector

    @classmethod
    def zeros(cls):
        return cls(cls.layout.zeros())


def _scalar_get(i):
    return lambda self: self.vector[i]


def _scalar_set(i):
    def set_(self, value):
        self.vector[i] = value
    return set_


def _block_get(s):
    return lambda self: self.vector[s]


def _matrix_get(s, shape):
    return lambda self: self.vector[s].reshape(shape)


def _block_set(s):
    def set_(self, value):
        if type(value) is tuple:  # the float kernels' results: numpy takes them as they are
            self.vector[s] = value
        else:
            self.vector[s] = np.asarray(value, dtype=float).reshape(-1)
    return set_


# -- truth (plant outputs) ------------------------------------------------------------------

TRUTH_STATE = VectorLayout(
    "TruthState",
    [
        ("p_IB_I", 3, "m"),  # position of the vehicle's reference point from Earth's centre, in I
        ("v_IB_I", 3, "m/s"),  # its inertial velocity, in I
        ("q_IB", 4, "1"),  # attitude, scalar-first Hamilton quaternion (B to I)
        ("w_IB_B", 3, "rad/s"),  # body angular velocity relative to I, in B
        ("mass", 1, "kg"),  # current stack mass
        ("stage", 1, "1"),  # 1..4: the stage flying (P80, Z23, Z9, AVUM)
    ],
)
"""Truth state of the vehicle: the plant's `truth_state` output port."""

SENSED_INTEGRALS = VectorLayout(
    "SensedIntegrals",
    [
        ("int_specific_force_B", 3, "m/s"),  # integral of specific force in the moving B axes
        ("int_w_IB_B", 3, "rad"),  # integral of the body rate in the moving B axes
        ("W_I", 3, "m/s"),  # apparent velocity: integral of R_IB specific_force_B (inertial)
    ],
)
"""Running integrals of what the sensors sense (the plant's `sensed_integrals` output port).

Differencing them between two sample times gives a real IMU's raw velocity and angle increments
(with coning and sculling as they truly are) and a platform's apparent-velocity increment.
"""

FLIGHT_QUANTITIES = VectorLayout(
    "FlightQuantities",
    [
        ("altitude", 1, "m"),  # geodetic height above the WGS-84 ellipsoid
        ("latitude", 1, "rad"),  # geodetic latitude
        ("longitude", 1, "rad"),
        ("airspeed", 1, "m/s"),  # speed relative to the (moving) air
        ("mach", 1, "1"),
        ("dynamic_pressure", 1, "Pa"),
        ("alpha_total", 1, "rad"),  # total angle of attack
        ("alpha_pitch", 1, "rad"),  # angle of attack in the B X-Y plane (about Z_B)
        ("alpha_yaw", 1, "rad"),  # sideslip in the B X-Z plane (about Y_B)
        ("thrust", 1, "N"),  # delivered thrust magnitude
        ("density", 1, "kg/m^3"),  # dispersed air density
        ("speed_E", 1, "m/s"),  # speed relative to the rotating Earth
    ],
)
"""Flight quantities for logs and plots: the plant's `flight_quantities` output port."""

# -- commands (plant inputs) ----------------------------------------------------------------

TVC_DEFLECTION = VectorLayout(
    "TvcDeflection",
    [
        ("pitch", 1, "rad"),  # nozzle deflection giving a moment about +Z_B
        ("yaw", 1, "rad"),  # nozzle deflection giving a moment about +Y_B
    ],
)
"""Nozzle deflection of the burning solid stage: the plant's `tvc_deflection` input port."""

ROLL_TORQUE = VectorLayout("RollTorque", [("roll_torque_B", 1, "N m")])
"""Roll and attitude control torque about X_B (RACS): the plant's `roll_torque` input port."""

ATTITUDE_TORQUE = VectorLayout("AttitudeTorque", [("torque_B", 3, "N m")])
"""Reaction-control torque of the upper stage, in B: the plant's `racs_torque` input port."""

ENGINE_COMMAND = VectorLayout("EngineCommand", [("throttle", 1, "1")])
"""Liquid upper-stage engine on (1) or off (0): the plant's `engine_command` input port."""

ATTITUDE_COMMAND = VectorLayout(
    "AttitudeCommand",
    [
        ("q_IB", 4, "1"),  # commanded attitude, B to I
        ("w_IB_B", 3, "rad/s"),  # commanded body rate
    ],
)
"""Commanded attitude: the plant's `attitude_command` input port, used in kinematic mode."""


@dataclass(frozen=True)
class StageEvent:
    """One event of the flight timeline (P80 separation, fairing jettison ...)."""

    name: str  # snake_case, as in the VV01 timeline: "p80_separation", "z9_ignition" ...
    t_s: float  # time from lift-off


def frozen(a) -> np.ndarray:
    """A read-only float copy of ``a``: the arrays of the frozen dataclasses that ports carry."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class NavSolution:
    """The onboard navigation solution: what guidance and the autopilot fly on.

    Position and velocity are in the launch frame L (the paper's INCS, the navigation frame),
    attitude is q_LB. Arrays are read-only copies: a port value is shared, never mutated.
    """

    t_s: float  # time of validity, from lift-off
    p_L: np.ndarray  # position of the vehicle from L's origin (the pad at lift-off), in L, m
    v_L: np.ndarray  # inertial velocity, in L, m/s
    q_LB: np.ndarray  # attitude, scalar-first quaternion (B to L)
    w_IB_B: np.ndarray  # body rate relative to inertial space, in B, rad/s
    valid: bool = True
    source: str = ""  # "perfect", "gsp", "sins", "loose", "tight" ...
    covariance: np.ndarray | None = None  # 6x6 of (p_L, v_L) when the source estimates it

    def __deepcopy__(self, memo):  # immutable: Drake's copies of a port value may share it
        return self

    @classmethod
    def make(cls, t_s, p_L, v_L, q_LB, w_IB_B, valid=True, source="", covariance=None):
        cov = None if covariance is None else frozen(covariance)
        return cls(float(t_s), frozen(p_L), frozen(v_L), frozen(q_LB), frozen(w_IB_B),
                   bool(valid), source, cov)


NAV_INVALID = NavSolution.make(0.0, np.zeros(3), np.zeros(3), [1.0, 0.0, 0.0, 0.0],
                               np.zeros(3), valid=False, source="none")
"""The model value of nav_solution ports: no solution yet."""

GUIDANCE_COMMAND = VectorLayout(
    "GuidanceCommand",
    [
        ("q_LB", 4, "1"),  # commanded attitude, B to L
        ("w_LB_B", 3, "rad/s"),  # commanded body rate (feed-forward)
        ("throttle", 1, "1"),  # liquid upper-stage engine on (1) / off (0)
        ("phase", 1, "1"),  # guidance phase code (lvnav.control.guidance.Phase)
    ],
)
"""Guidance's output to the autopilot: attitude to hold and the engine command."""

# -- sensors ----------------------------------------------------------------------------------

IMU_INCREMENTS = VectorLayout(
    "ImuIncrements",
    [
        ("dv_S", 3, "m/s"),  # integrated specific force over the last sample, in S
        ("dtheta_S", 3, "rad"),  # integrated body rate over the last sample, in S
    ],
)
"""The strapdown IMU's raw increments of its last sample: the `StrapdownImu` `measurement` port.

Measured (errors included), in the sensor axes S, which coincide with B up to the IMU's
misalignment; coning and sculling are as the raw sensors give them (not compensated).
"""

PLATFORM_MEASUREMENT = VectorLayout(
    "PlatformMeasurement",
    [
        ("dW_P", 3, "m/s"),  # apparent-velocity increment of the last sample, accelerometer axes
        ("gimbal_angles", 3, "rad"),  # pitch, yaw, roll of B relative to the platform P
    ],
)
"""The gyro-stabilized platform's last sample: the `GyroStabilizedPlatform` `measurement` port.

``dW_P`` is what the integrating accelerometers on the platform read over the sample (the
paper's dW_ACC: misalignment, gains, additive error and dead band included), in the axes of the
accelerometer block, which coincide with the platform's P up to its misalignment R_a.
``gimbal_angles`` are the measured (pitch, yaw, roll) of the body relative to the platform, in
the convention of :func:`lvnav.frames.rotmat_from_pitch_yaw_roll` with P in place of L:
``R_PB = rotmat_from_pitch_yaw_roll(pitch, yaw, roll)`` (B to P).
"""

# -- analysis ---------------------------------------------------------------------------------

NAVIGATION_ERROR = VectorLayout(
    "NavigationError",
    [
        ("t", 1, "s"),  # time of validity of the compared navigation solution
        ("dp_L", 3, "m"),  # navigated minus true position, in L (INCS)
        ("dv_L", 3, "m/s"),  # navigated minus true inertial velocity, in L
        ("radius", 1, "m"),  # navigated minus true geocentric distance (error along the radius)
        ("valid", 1, "1"),  # 1 once a solution has been compared
        ("nees_p", 1, "1"),  # dp^T P_pp^-1 dp with the solution's own covariance (nan: none)
        ("nees_v", 1, "1"),  # the same for the velocity
        ("sigma_p_L", 3, "m"),  # the solution's 1-sigma per axis in L (nan: no covariance)
        ("sigma_v_L", 3, "m/s"),
    ],
)
"""The navigation error at one instant: the `NavigationErrorMonitor` `navigation_error` port.
The normalized estimation errors squared (NEES) are chi-square with 3 degrees of freedom for a
consistent estimator (Bar-Shalom, Li and Kirubarajan, "Estimation with Applications to Tracking
and Navigation", section 5.4)."""

# -- GPS ----------------------------------------------------------------------------------------


def _frozen_int(a) -> np.ndarray:
    out = np.array(a, dtype=np.int64).reshape(-1)
    out.setflags(write=False)
    return out


def _frozen_bool(a) -> np.ndarray:
    out = np.array(a, dtype=bool).reshape(-1)
    out.setflags(write=False)
    return out


def _frozen_rows(a, n: int) -> np.ndarray:
    out = np.array(a, dtype=float).reshape(n, 3)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class GpsSatellites:
    """The GPS satellites at one instant: the `GpsConstellation` `satellites` port.

    One element per satellite of the constellation (index i is PRN ``prn[i]``, in PRN order).
    Positions and velocities are in E (ECEF, WGS 84), velocities relative to E, at the
    instant (week, seconds) itself; clocks follow IS-GPS-200 (GPS time = satellite time -
    clock_s). "Broadcast" is what the navigation message (or almanac) says; "true" adds this
    run's ephemeris and clock errors, or is the precise products' satellite (centre of mass,
    precise clock with the relativistic term and T_GD): the signal comes from the true
    satellite, the receiver reports the broadcast one.

    ``evaluate`` gives the same satellites at other instants with the
    same ephemeris records (the receiver's transmit times): ``at_offsets``.
    """

    t_s: float  # time from lift-off of the instant
    gps_week: int  # full GPS week of the instant
    gps_seconds: float  # seconds of that week, GPS time
    prn: np.ndarray  # (n,) int
    healthy: np.ndarray  # (n,) bool: the record in force says healthy, and one is close enough
    p_E: np.ndarray  # (n, 3) broadcast position, m
    v_E: np.ndarray  # (n, 3) broadcast velocity relative to E, m/s
    clock_s: np.ndarray  # (n,) broadcast clock offset, s (relativistic term and T_GD included)
    clock_drift: np.ndarray  # (n,) its rate, s/s
    p_true_E: np.ndarray  # (n, 3) true position, m
    v_true_E: np.ndarray  # (n, 3) true velocity relative to E, m/s
    clock_true_s: np.ndarray  # (n,) true clock offset, s
    clock_drift_true: np.ndarray  # (n,) s/s
    ion_alpha: np.ndarray | None = None  # Klobuchar alpha_0..3 of the navigation message
    ion_beta: np.ndarray | None = None  # Klobuchar beta_0..3
    evaluate: object = None  # callable (index, dt_s) -> GpsSatellites; see at_offsets

    def __deepcopy__(self, memo):  # immutable: Drake's copies of a port value may share it
        return self

    def __len__(self):
        return int(self.prn.size)

    @classmethod
    def make(cls, t_s, gps_week, gps_seconds, prn, healthy, p_E, v_E, clock_s, clock_drift,
             p_true_E=None, v_true_E=None, clock_true_s=None, clock_drift_true=None,
             ion_alpha=None, ion_beta=None, evaluate=None):
        """Read-only copies of the arrays; the true states default to the broadcast ones."""
        prn = _frozen_int(prn)
        n = prn.size
        p = _frozen_rows(p_E, n)
        v = _frozen_rows(v_E, n)
        clk = frozen(np.reshape(clock_s, n))
        drift = frozen(np.reshape(clock_drift, n))
        return cls(
            float(t_s), int(gps_week), float(gps_seconds), prn, _frozen_bool(healthy), p, v,
            clk, drift,
            p if p_true_E is None else _frozen_rows(p_true_E, n),
            v if v_true_E is None else _frozen_rows(v_true_E, n),
            clk if clock_true_s is None else frozen(np.reshape(clock_true_s, n)),
            drift if clock_drift_true is None else frozen(np.reshape(clock_drift_true, n)),
            None if ion_alpha is None else frozen(ion_alpha),
            None if ion_beta is None else frozen(ion_beta),
            evaluate,
        )

    def at_offsets(self, index, dt_s) -> "GpsSatellites":
        """Satellites ``index`` (positions in this message) each at its own instant t + dt_s[i]
        (s), with the ephemeris records in force at t; its ``t_s`` and GPS time are those of t.
        """
        if self.evaluate is None:
            raise ValueError("these satellite states carry no ephemeris to evaluate")
        return self.evaluate(np.asarray(index, dtype=np.int64),
                             np.asarray(dt_s, dtype=float))


GPS_SATELLITES_NONE = GpsSatellites.make(0.0, 0, 0.0, [], [], np.zeros((0, 3)),
                                         np.zeros((0, 3)), [], [])
"""An empty constellation (the model value of ``satellites`` ports)."""


@dataclass(frozen=True, eq=False)
class GpsObservables:
    """One receiver epoch: the `GpsReceiver` `observables` port.

    One element per tracked satellite, in PRN order. The epoch is the true GPS time of
    reception (the receiver clock's bias is in the pseudoranges, not in the time tag). The
    satellite states are the broadcast ones (what the receiver decodes) at the signal's
    transmit time, in E *at the transmit time*: the user applies the Earth's rotation during
    the signal's flight (Sagnac) itself. Pseudorange rates are what a frequency-lock loop's
    Doppler gives (positive when the range grows).
    """

    t_s: float  # time from lift-off of the epoch (nan: no epoch yet)
    gps_week: int
    gps_seconds: float
    prn: np.ndarray  # (n,) int
    pseudorange_m: np.ndarray  # (n,) m
    pseudorange_rate_m_s: np.ndarray  # (n,) m/s
    sat_p_E: np.ndarray  # (n, 3) broadcast satellite position at transmit time, m
    sat_v_E: np.ndarray  # (n, 3) broadcast satellite velocity relative to E, m/s
    sat_clock_s: np.ndarray  # (n,) broadcast satellite clock offset at transmit time, s
    sat_clock_drift: np.ndarray  # (n,) s/s
    cn0_dbhz: np.ndarray  # (n,) carrier-to-noise density, dB-Hz
    sigma_pseudorange_m: np.ndarray  # (n,) the code loop's thermal-noise sigma (from C/N0), m
    sigma_rate_m_s: np.ndarray  # (n,) the frequency loop's thermal-noise sigma, m/s
    ion_alpha: np.ndarray | None = None  # Klobuchar coefficients decoded from the message
    ion_beta: np.ndarray | None = None

    def __deepcopy__(self, memo):
        return self

    def __len__(self):
        return int(self.prn.size)

    @property
    def valid(self) -> bool:
        """True once an epoch has been measured (it may still track no satellite)."""
        return bool(np.isfinite(self.t_s))

    def subset(self, keep, pseudorange_m=None) -> "GpsObservables":
        """The same epoch with only the satellites ``keep`` selects (a boolean mask or
        indices), optionally with other pseudoranges (n,) before the selection."""
        rho = self.pseudorange_m if pseudorange_m is None else np.asarray(pseudorange_m)
        return GpsObservables.make(
            self.t_s, self.gps_week, self.gps_seconds, self.prn[keep], rho[keep],
            self.pseudorange_rate_m_s[keep], self.sat_p_E[keep], self.sat_v_E[keep],
            self.sat_clock_s[keep], self.sat_clock_drift[keep], cn0_dbhz=self.cn0_dbhz[keep],
            sigma_pseudorange_m=self.sigma_pseudorange_m[keep],
            sigma_rate_m_s=self.sigma_rate_m_s[keep], ion_alpha=self.ion_alpha,
            ion_beta=self.ion_beta)

    @classmethod
    def make(cls, t_s, gps_week, gps_seconds, prn, pseudorange_m, pseudorange_rate_m_s,
             sat_p_E, sat_v_E, sat_clock_s, sat_clock_drift, cn0_dbhz=None,
             sigma_pseudorange_m=None, sigma_rate_m_s=None, ion_alpha=None, ion_beta=None):
        """Read-only copies; missing C/N0 and sigmas default to 45 dB-Hz, 1 m and 0.1 m/s."""
        prn = _frozen_int(prn)
        n = prn.size

        def vec(a, default):
            return frozen(np.full(n, default) if a is None else np.reshape(a, n))

        return cls(
            float(t_s), int(gps_week), float(gps_seconds), prn,
            vec(pseudorange_m, 0.0), vec(pseudorange_rate_m_s, 0.0),
            _frozen_rows(sat_p_E, n), _frozen_rows(sat_v_E, n),
            vec(sat_clock_s, 0.0), vec(sat_clock_drift, 0.0), vec(cn0_dbhz, 45.0),
            vec(sigma_pseudorange_m, 1.0), vec(sigma_rate_m_s, 0.1),
            None if ion_alpha is None else frozen(ion_alpha),
            None if ion_beta is None else frozen(ion_beta),
        )


GPS_OBSERVABLES_NONE = GpsObservables.make(float("nan"), 0, 0.0, [], [], [], np.zeros((0, 3)),
                                           np.zeros((0, 3)), [], [])
"""No epoch yet: the model value of ``observables`` ports."""


@dataclass(frozen=True, eq=False)
class GpsSolution:
    """A GPS position-velocity-time solution: the `GpsNavigator` `gps_solution` port.

    The receiver's own navigation (least squares of one epoch, or its Kalman filter), in E.
    The covariance is that of the 8 states (p_E m, v_E m/s, c * clock bias m, c * clock drift
    m/s); the DOPs are those of the geometry used (unit weights, local ENU).
    """

    t_s: float  # time of validity (the receiver epoch), from lift-off
    gps_week: int
    gps_seconds: float
    p_E: np.ndarray  # (3,) antenna position in E, m
    v_E: np.ndarray  # (3,) its velocity relative to E, in E, m/s
    clock_bias_s: float  # receiver clock bias, s (receiver time - GPS time)
    clock_drift: float  # its rate, s/s
    covariance: np.ndarray  # (8, 8) of (p_E, v_E, c bias, c drift)
    gdop: float = float("nan")
    pdop: float = float("nan")
    hdop: float = float("nan")
    vdop: float = float("nan")
    tdop: float = float("nan")
    n_satellites: int = 0  # satellites used
    valid: bool = True
    source: str = ""  # "gps_ls" (one epoch) or "gps_kf" (the receiver's filter)
    n_excluded: int = 0  # satellites of the epoch its gate or fault exclusion left out
    alarms: int = 0  # the filter's health alarms active (bit k: filter_health.ALARMS[k])

    def __deepcopy__(self, memo):
        return self

    @classmethod
    def make(cls, t_s, gps_week, gps_seconds, p_E, v_E, clock_bias_s, clock_drift, covariance,
             dops=(float("nan"),) * 5, n_satellites=0, valid=True, source="", n_excluded=0,
             alarms=0):
        """Read-only copies; ``dops`` is (GDOP, PDOP, HDOP, VDOP, TDOP)."""
        g, p, h, v, t = (float(d) for d in dops)
        return cls(float(t_s), int(gps_week), float(gps_seconds), frozen(p_E), frozen(v_E),
                   float(clock_bias_s), float(clock_drift),
                   frozen(np.reshape(covariance, (8, 8))), g, p, h, v, t, int(n_satellites),
                   bool(valid), source, int(n_excluded), int(alarms))


GPS_SOLUTION_INVALID = GpsSolution.make(float("nan"), 0, 0.0, np.zeros(3), np.zeros(3), 0.0,
                                        0.0, np.zeros((8, 8)), valid=False, source="none")
"""No GPS solution yet: the model value of ``gps_solution`` ports."""
