"""The gyro-stabilized platform (GSP) and its integrating accelerometers: the model functions and
the :class:`GyroStabilizedPlatform` system (seed paper, "The Mathematical Model of INS of the
Launch Vehicle Using Gyrostabilized Platform").

The platform embodies the onboard navigation frame (the paper's NCS1 / ONCS, here P). Ideally P
is the launch frame L (the paper's INCS); in fact it differs by the alignment errors and by the
gyros' drift. The accelerometer block on it measures the apparent-velocity increments dW_P, and
the gimbal pick-offs give the body's attitude relative to P. The paper's chain, per sample of
length dt (symbols as printed; frames in lvnav's monogram notation of DESIGN section 2):

    X_NCS1 = R_HB X_INCS               R_HB = R_{P0 L}: the aligned platform P0
    D_GSP  = E + M_GSP(eps)            the drift of P from P0, eps the drift angles
    eps_{i+1} = eps_i + omega dt       omega = free drift + g-dependent drift
    dW_ONCS = R_a D_GSP R_HB dW_INCS   the true increment in the accelerometer axes
    dW_ACC_i = (dW_ONCS_i + dW_i) S_i  gains S_i, additive error dW_i; then the dead band

Deviations from the printed formulas (DESIGN section 5), each implemented in the function named:

1. Alignment (:func:`alignment_matrix`): the paper prints R_HB = R_x(dH) R_y(dV) R_z(dA),
   written for a frame whose vertical is Z. In lvnav's L the vertical is Y_L, so the azimuth
   error dA is the turn about Y: R_HB = R_x(dH) R_y(dA) R_z(dV), with dH (horizon) about the
   downrange X_L and dV (vertical) about Z_L, the tilt of the vertical in the trajectory plane.
2. Drift of the axes (:func:`drift_rotation`): D_GSP = E + M_GSP(eps),
   M = [[0, e3, -e2], [-e3, 0, e1], [e2, -e1, 0]], is the first-order form of the passive
   rotation by the rotation vector eps (the platform's axes turned by +eps from P0). It is
   implemented exactly: R_{P P0} = transpose of the active rotation exp([eps]x), which equals
   E + M(eps) to first order in |eps|. eps is taken in the aligned platform axes P0 (the paper:
   "in projection onto INCS axes"; the two differ by the alignment error, second order).
3. Drift rate (:func:`drift_rate`): the printed M_eps has an inconsistent third row (and rows 2
   and 3 couple every axis to the z acceleration). lvnav uses the three-term model the text
   describes, one coefficient vector each, with a = dW_P / dt the sample's mean specific force in
   the platform axes and g0 standard gravity:
       omega_i = free_i + acc_i a_i / g0 + unbalance_i a_k / g0 + rigidity_i a_i a_k / g0^2,
   k = k(i) = (z, x, y) for i = (x, y, z): the axis of gyro i's kinematic moment. Row 1 is the
   paper's (x couples to z); rows 2 and 3 are made consistent with it by the cyclic permutation.
   The printed omega dt = eps_CB dt + M_eps (1/g)(1/dt) dW lacks a factor dt on its second term
   (it is a rate, not an angle); here omega dt = (free + M_eps a / g0) dt.
4. The acceleration that drives the truth's drift is the *true* specific force in the platform
   axes over the sample (the physical cause); the onboard preprocessor can only use the measured
   one (:mod:`lvnav.navigation.platform`).
5. The additive error dW_i (the paper: "random measurement errors", unspecified) is a constant
   per-run bias b plus white noise: dW_i = b_i dt + vrw sqrt(dt) N(0, 1) per sample.
6. Gimbal angles (:func:`gimbal_angles`): the paper lists the measured angles (theta, phi,
   gamma) but gives no model of them. Here they are the (pitch, yaw, roll) of B relative to the
   real platform P in the convention of :func:`lvnav.frames.rotmat_from_pitch_yaw_roll` (the
   ``PLATFORM_MEASUREMENT`` contract), plus a per-run bias and white noise per sample ([EST]).

Random draws: :func:`draw_platform_errors` draws its 27 standard normals in one fixed order
whatever the grade, so switching one term off never shifts the others' draws; a sample draws 6
(accelerometer noise x, y, z, then gimbal noise pitch, yaw, roll).

The system's per-sample path is written in plain float arithmetic (DESIGN section 11); the numpy
functions here are its reference, and a test holds the two equal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem

from lvnav import messages as msg
from lvnav.frames import (
    LaunchFrame,
    R_x,
    R_y,
    R_z,
    pitch_yaw_roll_from_rotmat,
    quat_from_rotation_vector,
    quat_from_rotation_vector_xyz,
    quat_multiply_xyz,
    quat_rotate_inverse_xyz,
    quat_to_rotmat,
    rotmat_to_quat,
)
from lvnav.messages import frozen
from lvnav.models.grades import STANDARD_GRAVITY_M_S2, PlatformGrade
from lvnav.rng import NOISE_BLOCK_SAMPLES, NoiseBlocks  # noqa: F401 (NOISE_BLOCK_SAMPLES re-exported)

UNBALANCE_AXIS = (2, 0, 1)
"""k(i): the axis of gyro i's kinematic moment, for i = x, y, z (deviation 3)."""

N_ERROR_NORMALS = 27
"""Standard normals :func:`draw_platform_errors` draws (the order is in its docstring)."""

N_NORMALS_PER_SAMPLE = 6
"""Standard normals one sample draws: accelerometer noise (3), gimbal-angle noise (3)."""

_G0 = STANDARD_GRAVITY_M_S2


# --- the error draw -----------------------------------------------------------------------


@dataclass(frozen=True)
class PlatformErrors:
    """One run's platform errors, SI units (drawn once per run by :func:`draw_platform_errors`).

    Attributes:
        alignment_rad: (dA, dH, dV), the azimuth, horizon and vertical alignment errors, rad.
        R_HB: the alignment matrix R_{P0 L} = R_x(dH) R_y(dA) R_z(dV), (3, 3) (deviation 1).
        accelerometer_misalignment_rad: (dX, dY, dZ) of the accelerometer block, rad.
        R_a: the block's misalignment R_x(dX) R_y(dY) R_z(dZ), (3, 3): P to the accelerometer
            axes.
        scale: the gains S_i = 1 + N(0, sigma), (3,), dimensionless.
        accelerometer_bias: the constant additive error b, m/s^2, (3,), accelerometer axes.
        vrw: the white additive error, m/s/sqrt(s).
        deadband: the dead band, m/s.
        free_drift: the actual free drift eps_CB (expected + random part), rad/s, (3,).
        acceleration_drift: eps_iy, rad/s per g, (3,).
        unbalance_drift: eps_ik, rad/s per g, (3,).
        rigidity_drift: eps_iHP, rad/s per g^2, (3,).
        gimbal_bias: the constant error of (pitch, yaw, roll), rad, (3,).
        gimbal_noise: the white error of each gimbal angle per sample, rad.
    """

    alignment_rad: np.ndarray
    R_HB: np.ndarray
    accelerometer_misalignment_rad: np.ndarray
    R_a: np.ndarray
    scale: np.ndarray
    accelerometer_bias: np.ndarray
    vrw: float
    deadband: float
    free_drift: np.ndarray
    acceleration_drift: np.ndarray
    unbalance_drift: np.ndarray
    rigidity_drift: np.ndarray
    gimbal_bias: np.ndarray
    gimbal_noise: float

    @classmethod
    def none(cls) -> PlatformErrors:
        """A perfect platform: identity matrices, unit gains, every other term zero."""
        z = frozen(np.zeros(3))
        eye = frozen(np.eye(3))
        return cls(z, eye, z, eye, frozen(np.ones(3)), z, 0.0, 0.0, z, z, z, z, z, 0.0)


def alignment_matrix(dA_rad: float, dH_rad: float, dV_rad: float) -> np.ndarray:
    """R_HB = R_{P0 L} (3, 3) of the alignment errors (rad): R_x(dH) R_y(dA) R_z(dV).

    Passive rotations of :mod:`lvnav.frames`: X_P0 = R_HB X_L. dA (azimuth) turns about the
    vertical Y_L, dH (horizon) about X_L, dV (vertical) about Z_L. Deviation 1 of the module
    docstring: the paper prints R_x(dH) R_y(dV) R_z(dA), for a frame with Z vertical.
    """
    return R_x(dH_rad) @ R_y(dA_rad) @ R_z(dV_rad)


def accelerometer_misalignment_matrix(dX_rad: float, dY_rad: float, dZ_rad: float):
    """The paper's R_a = R_x(dX) R_y(dY) R_z(dZ) (3, 3): platform axes P to the accelerometers'."""
    return R_x(dX_rad) @ R_y(dY_rad) @ R_z(dZ_rad)


def draw_platform_errors(grade: PlatformGrade, rng: np.random.Generator) -> PlatformErrors:
    """Draw one run's platform errors from the grade.

    Each term is normal, independent per axis; the drift coefficients are the grade's
    expectation plus its sigma times a standard normal, the others zero-mean (the gains 1 +
    N(0, sigma)). The 27 standard normals are drawn in one fixed order, whatever the grade:
    alignment (dA, dH, dV), free drift (x, y, z), acceleration drift, unbalance drift, rigidity
    drift, accelerometer misalignment (dX, dY, dZ), gains, accelerometer bias, gimbal bias
    (pitch, yaw, roll). The noise intensities and the dead band are copied in SI.
    """
    z = rng.standard_normal(N_ERROR_NORMALS)
    alignment = z[0:3] * np.array([grade.alignment_azimuth_sigma_si,
                                   grade.alignment_horizon_sigma_si,
                                   grade.alignment_vertical_sigma_si])
    misalignment = grade.accelerometer_misalignment_si * z[15:18]
    return PlatformErrors(
        alignment_rad=frozen(alignment),
        R_HB=frozen(alignment_matrix(*alignment)),
        accelerometer_misalignment_rad=frozen(misalignment),
        R_a=frozen(accelerometer_misalignment_matrix(*misalignment)),
        scale=frozen(1.0 + grade.accelerometer_scale_factor_si * z[18:21]),
        accelerometer_bias=frozen(grade.accelerometer_bias_si * z[21:24]),
        vrw=grade.accelerometer_vrw_si,
        deadband=grade.deadband_si,
        free_drift=frozen(np.array(grade.free_drift_expected_si)
                           + grade.free_drift_sigma_si * z[3:6]),
        acceleration_drift=frozen(np.array(grade.acceleration_drift_expected_si)
                                   + grade.acceleration_drift_sigma_si * z[6:9]),
        unbalance_drift=frozen(np.array(grade.unbalance_drift_expected_si)
                                + grade.unbalance_drift_sigma_si * z[9:12]),
        rigidity_drift=frozen(np.array(grade.rigidity_drift_expected_si)
                               + grade.rigidity_drift_sigma_si * z[12:15]),
        gimbal_bias=frozen(grade.gimbal_angle_bias_sigma_si * z[24:27]),
        gimbal_noise=grade.gimbal_angle_noise_si,
    )


# --- the model, term by term (numpy reference) -----------------------------------------------


def drift_rate(a_P, free, acceleration, unbalance, rigidity) -> np.ndarray:
    """The platform's drift rate omega (rad/s, (3,)) under the specific force ``a_P`` (deviation 3).

    omega_i = free_i + acceleration_i a_i / g0 + unbalance_i a_k / g0
              + rigidity_i a_i a_k / g0^2,   k = UNBALANCE_AXIS[i] = (z, x, y)[i].

    Args:
        a_P: the sample's mean specific force in the platform axes, m/s^2 (3,).
        free: free drift eps_CB, rad/s (3,).
        acceleration: eps_iy, rad/s per g (3,).
        unbalance: eps_ik, rad/s per g (3,).
        rigidity: eps_iHP, rad/s per g^2 (3,).
    """
    a = np.asarray(a_P, dtype=float) / _G0
    a_k = a[list(UNBALANCE_AXIS)]
    free, acceleration, unbalance, rigidity = (np.asarray(c, dtype=float) for c in (
        free, acceleration, unbalance, rigidity))
    return free + acceleration * a + unbalance * a_k + rigidity * a * a_k


def drift_matrix_first_order(eps) -> np.ndarray:
    """The paper's D_GSP = E + M_GSP(eps) (3, 3), M = [[0, e3, -e2], [-e3, 0, e1], [e2, -e1, 0]]."""
    e1, e2, e3 = (float(x) for x in eps)
    return np.eye(3) + np.array([[0.0, e3, -e2], [-e3, 0.0, e1], [e2, -e1, 0.0]])


def drift_rotation(eps) -> np.ndarray:
    """R_{P P0} (3, 3): the exact D_GSP, the passive rotation by the drift rotation vector eps.

    The platform's axes are turned by +eps (rad, in P0) from their aligned position, so the
    coordinate transform from P0 to P is the transpose of the active rotation by eps; to first
    order it is :func:`drift_matrix_first_order` (deviation 2).
    """
    return quat_to_rotmat(quat_from_rotation_vector(np.asarray(eps, dtype=float))).T


def platform_R_PL(R_HB, eps) -> np.ndarray:
    """R_PL = D_GSP R_HB (3, 3): L coordinates to the real platform's, with exact D_GSP."""
    return drift_rotation(eps) @ np.asarray(R_HB, dtype=float)


def accelerometer_reading(dW_P, dt_s: float, errors: PlatformErrors, z) -> np.ndarray:
    """The accelerometers' dW_ACC (m/s, (3,)) of the true increment ``dW_P`` in the platform axes.

    dW_ACC_i = ((R_a dW_P)_i + b_i dt + vrw sqrt(dt) z_i) S_i, then the dead band: a component
    with |dW_ACC_i| < deadband reads 0.

    Args:
        dW_P: the true apparent-velocity increment over the sample, in P, m/s (3,).
        dt_s: the sample's length, s.
        errors: the run's errors.
        z: three standard normals (the sample's accelerometer noise).
    """
    e = errors
    reading = (e.R_a @ np.asarray(dW_P, dtype=float) + e.accelerometer_bias * dt_s
               + e.vrw * math.sqrt(dt_s) * np.asarray(z, dtype=float)) * e.scale
    reading[np.abs(reading) < e.deadband] = 0.0
    return reading


def gimbal_angles(R_PL, R_LB, bias, noise) -> np.ndarray:
    """The measured gimbal angles (pitch, yaw, roll), rad (3,): of R_PB = R_PL R_LB, plus errors.

    Args:
        R_PL: the real platform's attitude, L to P (3, 3).
        R_LB: the body's true attitude, B to L (3, 3).
        bias: the constant errors, rad (3,).
        noise: this sample's noise, rad (3,) (the grade's sigma times standard normals).
    """
    R_PB = np.asarray(R_PL, dtype=float) @ np.asarray(R_LB, dtype=float)
    return (np.array(pitch_yaw_roll_from_rotmat(R_PB)) + np.asarray(bias, dtype=float)
            + np.asarray(noise, dtype=float))


def platform_sample(errors: PlatformErrors, eps, dW_L, R_LB, dt_s: float, z):
    """One platform sample, composed of the functions above: the reference of the system's update.

    Args:
        errors: the run's errors.
        eps: the drift angles at the sample's start, rad (3,).
        dW_L: the true apparent-velocity increment over the sample, in L, m/s (3,).
        R_LB: the body's true attitude at the sample's end (3, 3).
        dt_s: the sample's length, s.
        z: the sample's 6 standard normals (accelerometer 3, gimbal 3).

    Returns:
        (dW_ACC m/s (3,), gimbal angles rad (3,), eps at the sample's end rad (3,)). The increment
        is projected with the platform's attitude at the sample's start; the drift over the sample
        is driven by the true specific force in P; the gimbal angles are read at the sample's end.
    """
    z = np.asarray(z, dtype=float)
    e = errors
    dW_P = platform_R_PL(e.R_HB, eps) @ np.asarray(dW_L, dtype=float)
    omega = drift_rate(dW_P / dt_s, e.free_drift, e.acceleration_drift, e.unbalance_drift,
                       e.rigidity_drift)
    eps_next = np.asarray(eps, dtype=float) + omega * dt_s
    reading = accelerometer_reading(dW_P, dt_s, e, z[0:3])
    angles = gimbal_angles(platform_R_PL(e.R_HB, eps_next), R_LB, e.gimbal_bias,
                           e.gimbal_noise * z[3:6])
    return reading, angles, eps_next


# --- plain float kernels (the system's hot path) ----------------------------------------------


def _pitch_yaw_roll_of_quat(q0, q1, q2, q3):
    """pitch_yaw_roll_from_rotmat of R(q), from the five elements it needs; any |q| > 0."""
    r00 = q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3
    r10 = 2.0 * (q1 * q2 + q0 * q3)
    r20 = 2.0 * (q1 * q3 - q0 * q2)
    r21 = 2.0 * (q2 * q3 + q0 * q1)
    r22 = q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3
    return (math.atan2(r10, r00), math.atan2(-r20, math.hypot(r00, r10)), math.atan2(r21, r22))


# --- the system ------------------------------------------------------------------------------

"""Samples per block of noise: block b holds the normals of samples b B ... (b + 1) B - 1."""

PLATFORM_STATE = msg.VectorLayout(
    "GyroStabilizedPlatformState",
    [
        ("dW_P", 3, "m/s"),  # the measurement (the output port): the last sample's dW_P
        ("gimbal_angles", 3, "rad"),  # and its gimbal angles
        ("W_I_prev", 3, "m/s"),  # the input W_I at the previous sample
        ("eps", 3, "rad"),  # the drift angles now (rotation vector of P from P0, in P0)
        ("t_prev", 1, "s"),  # time of the previous sample
        ("k", 1, "1"),  # index of the next sample's noise (0 for the first full increment)
        ("latched", 1, "1"),  # 1 once the input has been latched
    ],
)
"""The platform's one discrete state group: the measurement first (the output port copies it)."""

_W = msg.SENSED_INTEGRALS.W_I
_Q_IB = msg.TRUTH_STATE.q_IB
_I_W_PREV = PLATFORM_STATE.slices["W_I_prev"].start
_I_EPS = PLATFORM_STATE.slices["eps"].start
_I_T_PREV = PLATFORM_STATE.index("t_prev")
_I_K = PLATFORM_STATE.index("k")
_I_LATCHED = PLATFORM_STATE.index("latched")


class GyroStabilizedPlatform(LeafSystem):
    """A gyro-stabilized platform with its integrating accelerometers and gimbal pick-offs.

    .. pydrake_system::

        name: GyroStabilizedPlatform
        input_ports:
        - sensed_integrals
        - truth_state
        output_ports:
        - measurement

    Ports (layouts in :mod:`lvnav.messages`):
        sensed_integrals: ``SENSED_INTEGRALS`` (9): the plant's running integrals; only W_I
            (m/s, the integral of the specific force in the inertial I) is used.
        truth_state: ``TRUTH_STATE`` (13): only q_IB (B to I) is used, for the gimbal angles.
        measurement: ``PLATFORM_MEASUREMENT`` (6): the last sample's dW_P (m/s, the
            accelerometer axes, errors included) and gimbal angles (rad, pitch, yaw, roll of B
            relative to P). A copy of the state's first 6 elements, with the state as its only
            prerequisite (``prerequisites_of_calc``): no direct feedthrough.

    Model (the module docstring, deviations 1 to 6): at each sample instant
    ``t_k = offset_s + k period_s`` the true increment since the previous sample is
    dW_L = R_LI (W_I(t_k) - W_I(t_{k-1})) (L is inertial, so this is exact, rotation of the body
    within the sample included); it is projected into the real platform axes with the
    attitude at the sample's start, R_PL = D_GSP(eps) R_HB; the drift angles advance by
    omega dt, omega driven by the true specific force in P over the sample; the accelerometers
    read dW_ACC = ((R_a dW_P) + b dt + vrw sqrt(dt) N) S with the dead band; the gimbal angles
    are those of R_PB = R_PL R_LB at t_k (R_LB = R_LI R_IB of the truth), plus bias and noise.
    The measurement is held until the next sample.

    State (discrete): one group, ``PLATFORM_STATE`` (15): the measurement (6, the output
    port), W_I at the previous sample, the drift angles eps, the previous sample's time, the
    sample index, the latched flag; read once and written once per sample.

    Update type: the periodic update is *unrestricted*, so a navigator sampling at the same
    instant with a discrete update reads this instant's fresh sample (DESIGN section 10).

    First sample: an initialization event (``Simulator.Initialize``) latches W_I and the time
    (eps = 0: the platform is aligned then), so the first increment covers [t0, t_1]; it also
    sets the gimbal angles of the attitude at t0 (with their bias, without noise) and dW_P = 0.
    A sample at t0 itself has zero length and changes nothing. A context never initialized
    latches at its first periodic update.

    Randomness: the run's errors are drawn at construction from ``rng``
    (:func:`draw_platform_errors`), then a 63-bit noise seed. The noise comes in blocks of
    B = ``NOISE_BLOCK_SAMPLES`` samples, as :class:`StrapdownImu`'s: block b is
    ``default_rng(SeedSequence([noise_seed, b])).standard_normal((B, 6))`` and sample k's 6
    standard normals are its row k mod B, b = k div B (:meth:`sample_normals`), read only
    when a noise intensity is non-zero. A pure function of the seed and the sample index in
    the state (a re-run, cloned or restarted context reproduces it bitwise); the last block
    drawn is kept in a plain attribute keyed by b, a cache of that function, not state.

    Assumptions and limitations: the platform holds the orientation of L from the run's start
    (aligned on the pad to L, the launch frame frozen in inertial space at lift-off; before
    lift-off it does not follow the rotating Earth), up to R_HB and the drift: no platform servo
    dynamics, no stabilisation error from body motion, no gimbal lock modelling (the angles are
    the Euler angles of R_PB, singular at yaw = +-90 deg; the real platform's redundant gimbal
    avoids it); no lever arm (the accelerometers sense the specific force at the vehicle's
    reference point); no quantization beyond the dead band, no saturation, temperature or
    latency; the drift of a sample is driven by the sample's mean specific force.

    Paper: "The Mathematical Model of INS of the Launch Vehicle Using Gyrostabilized Platform"
    (R_HB, D_GSP, eps_{i+1} = eps_i + omega dt, M_eps, R_a, the gains, the dead band; Fig. 3).
    """

    def __init__(self, grade: PlatformGrade, frame: LaunchFrame, period_s: float,
                 rng: np.random.Generator, offset_s: float = 0.0):
        """
        Args:
            grade: the platform's error budget.
            frame: the launch frame L (gives R_LI).
            period_s: the sample period, s (50 Hz: 0.02; take it from the onboard clock).
            rng: this platform's generator (``lvnav.rng.element_rng(seed, "platform")``), used
                only here, at construction.
            offset_s: the first sample instant, s (samples at offset_s + k period_s).
        """
        super().__init__()
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        self._grade = grade
        self._frame = frame
        self._errors = draw_platform_errors(grade, rng)
        self._noise_seed = int(rng.integers(0, 2**63 - 1))
        self._period_s = float(period_s)
        self._offset_s = float(offset_s)
        e = self._errors

        # Constants of the hot path, as floats.
        R_LI = np.asarray(frame.R_IL, dtype=float).T
        M = e.R_HB @ R_LI  # R_{P0 I}: W_I increments straight to the aligned platform axes
        self._M = tuple(float(x) for x in M.ravel())
        self._q_P0I = tuple(float(x) for x in rotmat_to_quat(M))
        self._R_a = tuple(float(x) for x in e.R_a.ravel())
        self._scale = tuple(float(x) for x in e.scale)
        self._bias = tuple(float(x) for x in e.accelerometer_bias)
        self._coeffs = tuple(tuple(float(x) for x in c) for c in (
            e.free_drift, e.acceleration_drift, e.unbalance_drift, e.rigidity_drift))
        self._gimbal_bias = tuple(float(x) for x in e.gimbal_bias)
        self._noisy = e.vrw > 0.0 or e.gimbal_noise > 0.0
        self._noise = NoiseBlocks(self._noise_seed, N_NORMALS_PER_SAMPLE)

        self._integrals = self.DeclareVectorInputPort("sensed_integrals",
                                                      msg.SENSED_INTEGRALS.size)
        self._truth = self.DeclareVectorInputPort("truth_state", msg.TRUTH_STATE.size)
        self._state = self.DeclareDiscreteState(PLATFORM_STATE.size)
        self._output = self.DeclareVectorOutputPort(
            "measurement", msg.PLATFORM_MEASUREMENT.size, self._calc_measurement,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclareInitializationUnrestrictedUpdateEvent(self._latch)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, offset_s, self._update)

    @property
    def grade(self) -> PlatformGrade:
        return self._grade

    @property
    def errors(self) -> PlatformErrors:
        """This run's drawn errors (the truth, for error analysis)."""
        return self._errors

    @property
    def noise_seed(self) -> int:
        """The seed of the per-sample noise."""
        return self._noise_seed

    @property
    def period_s(self) -> float:
        return self._period_s

    @property
    def offset_s(self) -> float:
        return self._offset_s

    def sample_normals(self, k: int) -> list[float]:
        """Sample ``k``'s 6 standard normals (k = 0 for the first full increment).

        Row k mod B of block k div B (B = ``NOISE_BLOCK_SAMPLES``, the class docstring):
        accelerometer noise x, y, z, then gimbal noise pitch, yaw, roll. A fresh list.
        """
        return self._noise.row(k)

    def state_vector(self, context) -> np.ndarray:
        """The state in this system's ``context`` (``PLATFORM_STATE``), a copy."""
        return np.array(context.get_discrete_state(self._state).get_value())

    def drift_angle(self, context) -> np.ndarray:
        """The drift angles eps now, rad (3,): the rotation vector of P from P0, in P0."""
        return self.state_vector(context)[PLATFORM_STATE.eps]

    def R_PL(self, context) -> np.ndarray:
        """The real platform's attitude now, R_PL = D_GSP(eps) R_HB (3, 3)."""
        return platform_R_PL(self._errors.R_HB, self.drift_angle(context))

    # -- events ---------------------------------------------------------------------------

    def _calc_measurement(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[0:6])

    def _latch_into(self, context, state):
        W = self._integrals.Eval(context)[_W].tolist()
        q0, q1, q2, q3 = self._truth.Eval(context)[_Q_IB].tolist()
        angles = _pitch_yaw_roll_of_quat(*quat_multiply_xyz(self._q_P0I, (q0, q1, q2, q3)))
        b = self._gimbal_bias
        state.get_mutable_discrete_state(self._state).SetFromVector(
            [0.0, 0.0, 0.0, angles[0] + b[0], angles[1] + b[1], angles[2] + b[2]]
            + W + [0.0, 0.0, 0.0, context.get_time(), 0.0, 1.0])

    def _latch(self, context, state):
        self._latch_into(context, state)

    def _update(self, context, state):
        x = context.get_discrete_state(self._state).get_value().tolist()
        if x[_I_LATCHED] == 0.0:
            self._latch_into(context, state)
            return
        t = context.get_time()
        dt = t - x[_I_T_PREV]
        if dt <= 0.0:
            return  # a sample at the latch instant: nothing has elapsed
        k = x[_I_K]
        w0, w1, w2 = self._integrals.Eval(context)[_W].tolist()
        q_IB = self._truth.Eval(context)[_Q_IB].tolist()
        z = self.sample_normals(int(k)) if self._noisy else None
        i, j = _I_W_PREV, _I_EPS
        meas, eps = self._sample(w0 - x[i], w1 - x[i + 1], w2 - x[i + 2], x[j], x[j + 1],
                                 x[j + 2], q_IB, dt, z)
        state.get_mutable_discrete_state(self._state).SetFromVector(
            meas + [w0, w1, w2, eps[0], eps[1], eps[2], t, k + 1.0, 1.0])

    def _sample(self, d0, d1, d2, e0, e1, e2, q_IB, dt, z):
        """:func:`platform_sample` in floats: (measurement list (6), eps at the end (3,))."""
        m = self._M
        # the increment in the aligned axes P0, then in the real P (attitude at the start)
        v0 = m[0] * d0 + m[1] * d1 + m[2] * d2
        v1 = m[3] * d0 + m[4] * d1 + m[5] * d2
        v2 = m[6] * d0 + m[7] * d1 + m[8] * d2
        q_P0P = quat_from_rotation_vector_xyz(e0, e1, e2)
        p0, p1, p2 = quat_rotate_inverse_xyz(q_P0P, v0, v1, v2)
        # the drift over the sample, driven by the true specific force in P (deviation 3)
        inv = 1.0 / (dt * _G0)
        a0, a1, a2 = p0 * inv, p1 * inv, p2 * inv
        f, c, u, r = self._coeffs
        e0 += (f[0] + c[0] * a0 + u[0] * a2 + r[0] * a0 * a2) * dt
        e1 += (f[1] + c[1] * a1 + u[1] * a0 + r[1] * a1 * a0) * dt
        e2 += (f[2] + c[2] * a2 + u[2] * a1 + r[2] * a2 * a1) * dt
        # the accelerometers: R_a, additive error, gains, dead band
        ra = self._R_a
        b = self._bias
        s = self._scale
        n0 = ra[0] * p0 + ra[1] * p1 + ra[2] * p2 + b[0] * dt
        n1 = ra[3] * p0 + ra[4] * p1 + ra[5] * p2 + b[1] * dt
        n2 = ra[6] * p0 + ra[7] * p1 + ra[8] * p2 + b[2] * dt
        if z is not None:
            sigma = self._errors.vrw * math.sqrt(dt)
            n0 += sigma * z[0]
            n1 += sigma * z[1]
            n2 += sigma * z[2]
        n0 *= s[0]
        n1 *= s[1]
        n2 *= s[2]
        db = self._errors.deadband
        if abs(n0) < db:
            n0 = 0.0
        if abs(n1) < db:
            n1 = 0.0
        if abs(n2) < db:
            n2 = 0.0
        # the gimbal angles at the sample's end: q_PB = conj(q_{P0 P}) q_{P0 I} q_IB
        qe0, qe1, qe2, qe3 = quat_from_rotation_vector_xyz(e0, e1, e2)
        q_PI = quat_multiply_xyz((qe0, -qe1, -qe2, -qe3), self._q_P0I)
        pitch, yaw, roll = _pitch_yaw_roll_of_quat(*quat_multiply_xyz(q_PI, q_IB))
        gb = self._gimbal_bias
        pitch += gb[0]
        yaw += gb[1]
        roll += gb[2]
        if z is not None:
            sg = self._errors.gimbal_noise
            pitch += sg * z[3]
            yaw += sg * z[4]
            roll += sg * z[5]
        return [n0, n1, n2, pitch, yaw, roll], (e0, e1, e2)
