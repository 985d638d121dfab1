"""The navigation algorithm of an INS with a gyro-stabilized platform (GSP): the preprocessor, the
navigation block, and the :class:`PlatformNavigator` system (seed paper, "Algorithm for Solving a
Navigation Task Using GSP", Fig. 4).

The paper splits the algorithm in two blocks:

- the *preprocessor* compensates the systematic part of the platform's drift: over each sample
  it computes the expected drift dOmega_i = eps_CB_hat dt + M_z (1/g) dW_i with the drift
  model's mathematical expectations (the grade's ``*_expected``, never the run's drawn errors),
  accumulates sum dOmega and sum dW, and so determines the transform from the platform's
  frame ONCS (P) to INCS (L), kept as the quaternion Lambda (ONCS relative to INCS);
- the *navigation block* integrates dLambda/dt = 1/2 [E*] lambda, dV_g/dt = g(X),
  dX/dt = V_g + W_k with the onboard gravity g(X) through INCS -> ICS -> EGCS.

It cannot compensate the random part of the drift, the alignment errors R_HB or the
accelerometer block's errors (R_a, gains, biases): the navigator takes R_HB = R_a = I, unit
gains and zero biases, and those errors stay in its solution.

Deviations from the printed formulas (DESIGN section 5), each named where it is implemented:

1. The drift model (:func:`expected_drift_increment`): the printed M_z / M_eps has an
   inconsistent third row; the preprocessor uses the same three-term model as the platform's
   model (free drift, drift proportional to the acceleration along the gyro's own axis, gyro
   unbalance coupling axis i to the axis k(i) = (z, x, y) of its kinematic moment, lack of
   rigidity proportional to a_i a_k), with the expected coefficient vectors and the *measured*
   dW_P (the only one onboard). It is written here, not imported from the sensor model: it is
   the onboard software's model of the platform (DESIGN section 4).
2. The accumulation: the paper's "after 10 cycles ... sum over i = 1..61" disagree; the sums run
   over one navigation cycle (N = navigation_period_s / period_s samples).
3. Lambda: the printed E* has no consistent skew structure. Here Lambda = q_LP_hat is updated
   exactly by the rotation vector: Lambda = q(eps_hat), eps_hat = eps_hat_c + sum dOmega, with
   eps_hat_c the estimated drift angles at the cycle's start and the partial sum so far (so
   Lambda is current at every sample). This stands for the paper's integration of
   dLambda/dt = 1/2 [E*] lambda over the cycle with the accumulated sum dOmega, and it is the
   exact inverse of the platform model's attitude R_PL = D_GSP(eps) R_HB (rotation vector eps
   accumulated additively, eps_{i+1} = eps_i + omega dt) with R_HB = I: when eps_hat = eps and
   the other errors are off, the compensation is exact. R_Lambda is the quaternion's matrix with
   the printed (3,2) typo corrected (:func:`lvnav.frames.quat_to_rotmat`).
4. The reprojection dW_L = R_Lambda dW_P is applied per sample, with Lambda at the sample's
   start, and accumulated (dW and its integral dS, as :class:`StrapdownNavigator` does), rather
   than once to the cycle's sum dW: the platform turns during the cycle, and per-sample
   reprojection is exact under the model.
5. The navigation equations: dV_g/dt = g(X), dX/dt = V_g + W_k is the same system as
   dV/dt = n + g(X), dX/dt = V with V = V_g + W_k (W_k the apparent velocity), solved by
   :func:`lvnav.navigation.strapdown.translational_step`: the gravity at the step's predicted
   midpoint (second order), not at the position of the previous cycle as the paper prints
   (the StrapdownNavigator's deviation 3).
6. The attitude and body rate for the autopilot (the paper lists the gimbal angles among the
   preprocessor's inputs but gives no formula): q_LB = Lambda (x) q_PB(gimbal angles), and
   w_IB_B = (rotation vector of R_LB_prev^T R_LB) / h from consecutive samples (L is inertial).
   A GSP vehicle carries a separate rate-gyro package for its autopilot; it is not modelled, so
   the differenced rate carries the gimbal-angle noise amplified by 1/h (10 arcsec at 50 Hz:
   about 3e-3 rad/s rms).

The per-sample path is written in plain float arithmetic (DESIGN section 11).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus

from lvnav import messages as msg
from lvnav.frames import (
    quat_from_rotation_vector_xyz,
    quat_multiply_xyz,
    quat_rotate_xyz,
    quat_to_rotmat,
    w_IE_I,
)
from lvnav.models.grades import STANDARD_GRAVITY_M_S2, PlatformGrade
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.strapdown import (
    InertialNavigatorSystem,
    navigation_block_xyz,
    samples_per_cycle,
)

_G0 = STANDARD_GRAVITY_M_S2
_ZERO3 = (0.0, 0.0, 0.0)

# --- plain float kernels ------------------------------------------------------------------


def _quat_of_pitch_yaw_roll(pitch, yaw, roll):
    """q_PB of R_PB = rotmat_from_pitch_yaw_roll(pitch, yaw, roll): qz(pitch) qy(yaw) qx(roll)."""
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    a0, a1, a2, a3 = cp * cy, -sp * sy, cp * sy, sp * cy  # qz(pitch) (x) qy(yaw)
    return (a0 * cr - a1 * sr, a0 * sr + a1 * cr, a2 * cr + a3 * sr, a3 * cr - a2 * sr)


def _relative_rotation_vector(q_prev, q):
    """The rotation vector (rad) of conj(q_prev) (x) q, the shorter way round."""
    p0, p1, p2, p3 = q_prev
    q0, q1, q2, q3 = q
    w = p0 * q0 + p1 * q1 + p2 * q2 + p3 * q3
    x = p0 * q1 - p1 * q0 - p2 * q3 + p3 * q2
    y = p0 * q2 + p1 * q3 - p2 * q0 - p3 * q1
    z = p0 * q3 - p1 * q2 + p2 * q1 - p3 * q0
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    f = 2.0 / w if s < 1e-8 else 2.0 * math.atan2(s, w) / s
    return f * x, f * y, f * z


def _drift_increment(d0, d1, d2, dt, coeffs):
    """Deviation 1 on floats: the expected drift angles (rad) over a sample with increment d."""
    f, c, u, r = coeffs
    inv = 1.0 / (dt * _G0)
    a0, a1, a2 = d0 * inv, d1 * inv, d2 * inv
    return ((f[0] + c[0] * a0 + u[0] * a2 + r[0] * a0 * a2) * dt,
            (f[1] + c[1] * a1 + u[1] * a0 + r[1] * a1 * a0) * dt,
            (f[2] + c[2] * a2 + u[2] * a1 + r[2] * a2 * a1) * dt)


def _expected_coefficients(grade: PlatformGrade):
    return tuple(tuple(float(x) for x in c) for c in (
        grade.free_drift_expected_si, grade.acceleration_drift_expected_si,
        grade.unbalance_drift_expected_si, grade.rigidity_drift_expected_si))


# --- public plain functions ---------------------------------------------------------------


def expected_drift_increment(dW_P, dt_s: float, grade: PlatformGrade) -> np.ndarray:
    """The preprocessor's dOmega_i (rad, (3,)): the expected platform drift over one sample.

    dOmega_i = (free_i + acc_i a_i / g0 + unb_i a_k / g0 + rig_i a_i a_k / g0^2) dt, with
    a = dW_P / dt the measured mean specific force in the platform axes, k = (z, x, y)[i], and
    the grade's expected coefficient vectors only (deviation 1).

    Args:
        dW_P: the sample's measured apparent-velocity increment, m/s (3,).
        dt_s: the sample's length, s.
        grade: the platform's grade (its ``*_expected`` fields).
    """
    d = np.asarray(dW_P, dtype=float)
    return np.array(_drift_increment(float(d[0]), float(d[1]), float(d[2]), float(dt_s),
                                     _expected_coefficients(grade)))


def quat_from_gimbal_angles(pitch_rad: float, yaw_rad: float, roll_rad: float) -> np.ndarray:
    """q_PB (4,) of the gimbal angles: the quaternion of ``rotmat_from_pitch_yaw_roll``."""
    return np.array(_quat_of_pitch_yaw_roll(float(pitch_rad), float(yaw_rad), float(roll_rad)))


def platform_attitude_estimate(eps_hat) -> np.ndarray:
    """Lambda = q_LP_hat (4,): the estimated platform attitude of the drift angles eps_hat (rad).

    The exact inverse of the platform model's R_PL = D_GSP(eps) R_HB with R_HB = I (deviation 3):
    R_LP_hat = quat_to_rotmat(Lambda) is the active rotation by eps_hat.
    """
    e = np.asarray(eps_hat, dtype=float)
    return np.array(quat_from_rotation_vector_xyz(float(e[0]), float(e[1]), float(e[2])))


# --- the system -----------------------------------------------------------------------------

NAVIGATOR_STATE = msg.VectorLayout(
    "PlatformNavigatorState",
    [
        ("t", 1, "s"),  # time of the last consumed platform sample (the start time before any)
        ("samples", 1, "1"),  # platform samples consumed
        ("p_L", 3, "m"),  # published position, at t
        ("v_L", 3, "m/s"),  # published inertial velocity, at t
        ("q_LB", 4, "1"),  # attitude, at t
        ("w_IB_B", 3, "rad/s"),  # body rate over the last sample
        ("has_attitude", 1, "1"),  # 1 once q_LB is known (given at start or measured)
        ("eps_hat", 3, "rad"),  # the estimated drift angles of the platform, at t
        ("Lambda", 4, "1"),  # q_LP_hat = q(eps_hat): the paper's Lambda, ONCS relative to INCS
        ("t_cycle", 1, "s"),  # start of the current navigation cycle
        ("p_cycle_L", 3, "m"),  # the solution at t_cycle
        ("v_cycle_L", 3, "m/s"),
        ("dW_L", 3, "m/s"),  # apparent-velocity increment accumulated in the cycle, in L
        ("dS_L", 3, "m"),  # its integral over the cycle so far
        ("sum_dOmega", 3, "rad"),  # the preprocessor's expected drift accumulated in the cycle
        ("g_hold_L", 3, "m/s^2"),  # gravity for the between-cycle propagation
        ("n_cycle", 1, "1"),  # samples accumulated in the current cycle
    ],
)
"""Discrete state of :class:`PlatformNavigator` (one vector)."""

NavigatorState = NAVIGATOR_STATE.typed()
"""Typed views of :data:`NAVIGATOR_STATE`."""


class PlatformNavigator(InertialNavigatorSystem):
    """The GSP navigation algorithm: the preprocessor and the navigation block, in L.

    .. pydrake_system::

        name: PlatformNavigator
        input_ports:
        - platform_measurement
        output_ports:
        - nav_solution

    Ports (contracts in :mod:`lvnav.messages`):
        platform_measurement: ``PLATFORM_MEASUREMENT`` (6): the GyroStabilizedPlatform's
            ``measurement``, the last sample's dW_P (m/s, platform axes) and gimbal angles (rad,
            pitch, yaw, roll of B relative to P).
        nav_solution: abstract ``NavSolution`` at the time of the last consumed sample,
            ``source = "gsp"``, no covariance: p_L (m), v_L (m/s), q_LB, w_IB_B (rad/s).
            Computed from the discrete state only (``prerequisites_of_calc``): no direct
            feedthrough, so the closed loop has no algebraic loop.

    Algorithm (the module's deviations 1 to 6). At every platform sample of length h:
    dW_L = R_Lambda dW_P with Lambda at the sample's start; the preprocessor's expected drift
    dOmega (measured dW_P, expected coefficients) is added to eps_hat and to the cycle's
    sum dOmega, and Lambda = q(eps_hat); dW_L is accumulated (dW, and its integral dS); the
    attitude q_LB = Lambda (x) q_PB(gimbal angles) and the body rate from consecutive attitudes
    are published. Every N = navigation_period_s / period_s samples the navigation equations
    are solved once (:func:`lvnav.navigation.strapdown.translational_step`, the onboard g(X) at
    the step's midpoint), and the cycle's sums restart. Between the steps the published p, v are
    those of the cycle's start carried forward with the accumulated dW, dS and the gravity of the
    previous step, p = p_c + v_c tau + dS + g tau^2 / 2, v = v_c + dW + g tau, exactly as the
    StrapdownNavigator does, so every field of nav_solution is valid at its t_s at every sample.
    The default, navigation_period_s = 1 s, is the paper's rate; navigation_period_s = period_s
    solves the equations at every sample. The cycles start at t0_s.

    Timing contract (DESIGN section 10): the periodic *discrete* update has the platform's period
    and offset; the platform's update is *unrestricted*, so the navigator reads each instant's
    fresh sample. Each sample is consumed once: an event at or before the last consumed time (the
    zero-length sample at the start instant) is skipped, and the sample's length is the time
    since it. Build the platform and the navigator with the same ``period_s`` and ``offset_s``.

    Initial state: p0_L, v0_L at t0_s (the pad's: :meth:`on_pad`), eps_hat = 0 (the platform is
    taken as aligned to L at the start), and the attitude q0_LB if given. Without q0_LB the
    attitude is unknown until the first sample: the published q_LB is the identity and w_IB_B
    zero until then, and the first sample's w_IB_B is zero. t0_s must be the instant the platform
    latched its first sample (the simulation's start).

    Assumptions and limitations: the navigator knows only the grade's expected drift
    coefficients; the random drift, R_HB, R_a, the gains, the biases and the dead band are not
    compensated (the integration filter's job); the onboard gravity (J2 by default) against the
    truth's J2..J4; the body rate comes from differenced gimbal attitudes (no rate-gyro package
    modelled), so it carries the gimbal noise amplified by 1/h; no gimbal-lock handling.

    Paper: "Algorithm for Solving a Navigation Task Using GSP" (the preprocessor's dOmega and
    the sums, Lambda and E*, R_Lambda, dV_g/dt = g(X), dX/dt = V_g + W_k, g(X) via INCS -> ICS
    -> EGCS; Fig. 4).
    """

    _View = NavigatorState

    def __init__(self, onboard: OnboardModel, grade: PlatformGrade, p0_L, v0_L, t0_s: float,
                 period_s: float = 0.02, offset_s: float | None = None,
                 navigation_period_s: float = 1.0, q0_LB=None, w0_IB_B=None):
        """
        Args:
            onboard: the onboard model (gravity g(X) and the frame transforms).
            grade: the platform's grade; only its expected drift coefficients are used.
            p0_L, v0_L: position (m) and inertial velocity (m/s) in L at t0_s.
            t0_s: the start time, s from lift-off (the platform's first latch).
            period_s: the platform's sample period, s (its ``period_s``).
            offset_s: the platform's first sample instant, s (its ``offset_s``); default t0_s.
            navigation_period_s: the navigation-equation step, s, a whole multiple of period_s;
                1.0 (default) is the paper's 1 Hz, period_s every sample.
            q0_LB: the attitude at t0_s, scalar-first quaternion B to L; None: unknown until
                the first sample.
            w0_IB_B: the body rate published before the first sample, rad/s; default zero.
        """
        super().__init__()
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        self._n_per_cycle = samples_per_cycle(period_s, navigation_period_s)
        self._onboard = onboard
        self._grade = grade
        self._coeffs = _expected_coefficients(grade)
        self._period_s = float(period_s)
        self._t0_s = float(t0_s)
        offset = self._t0_s if offset_s is None else float(offset_s)

        st = NavigatorState.zeros()
        st.t = t0_s
        st.p_L = p0_L
        st.v_L = v0_L
        if q0_LB is None:
            st.q_LB = [1.0, 0.0, 0.0, 0.0]
        else:
            q0 = np.asarray(q0_LB, dtype=float)
            st.q_LB = q0 / np.linalg.norm(q0)
            st.has_attitude = 1.0
        st.w_IB_B = np.zeros(3) if w0_IB_B is None else w0_IB_B
        st.Lambda = [1.0, 0.0, 0.0, 0.0]
        st.t_cycle = t0_s
        st.p_cycle_L = p0_L
        st.v_cycle_L = v0_L
        st.g_hold_L = onboard.gravity_L(np.asarray(p0_L, dtype=float), t0_s)
        x0 = st.vector
        self._x0 = x0

        self._meas = self.DeclareVectorInputPort("platform_measurement",
                                                 msg.PLATFORM_MEASUREMENT.size)
        self._state = self.DeclareDiscreteState(x0)
        self._nav = self.DeclareAbstractOutputPort(
            "nav_solution", lambda: AbstractValue.Make(msg.NAV_INVALID), self._calc_nav_solution,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, offset, self._update)

    @classmethod
    def on_pad(cls, onboard: OnboardModel, grade: PlatformGrade, t0_s: float,
               **kwargs) -> PlatformNavigator:
        """A navigator started at rest on the pad at t0_s (``onboard.pad_state_L(t0_s)``).

        With ``q0_LB`` among the keyword arguments, the initial published body rate is the
        Earth's rate in B (unless ``w0_IB_B`` is given too).
        """
        p0, v0 = onboard.pad_state_L(t0_s)
        q0 = kwargs.get("q0_LB")
        if q0 is not None and kwargs.get("w0_IB_B") is None:
            R_LB = quat_to_rotmat(np.asarray(q0, dtype=float) / np.linalg.norm(q0))
            kwargs["w0_IB_B"] = R_LB.T @ onboard.frame.v_L_from_I(w_IE_I)
        return cls(onboard, grade, p0, v0, t0_s, **kwargs)

    @property
    def grade(self) -> PlatformGrade:
        return self._grade

    def advance(self, x, t_s: float, measurement) -> np.ndarray:
        """The state after consuming one platform sample at t_s, outside a Drake context.

        Args:
            x: the state (layout ``NAVIGATOR_STATE``), e.g. :meth:`initial_state`.
            t_s: the sample's time, s (after the state's ``t``).
            measurement: the sample (``PLATFORM_MEASUREMENT``: dW_P m/s, gimbal angles rad).

        Returns:
            The new state (a new array); the same computation as the system's update.
        """
        st = NavigatorState(np.array(x, dtype=float))
        t = float(t_s)
        if not t > st.t:
            raise ValueError(f"t_s = {t} is not after the state's time {st.t}")
        self._advance(st, t, np.asarray(measurement, dtype=float).tolist())
        return st.vector

    # -- events and outputs -------------------------------------------------------------

    def _update(self, context, discrete_state):
        st = NavigatorState(np.array(context.get_discrete_state(self._state).get_value()))
        t = context.get_time()
        if t <= st.t:
            return EventStatus.DidNothing()  # the zero-length sample at the start instant
        self._advance(st, t, self._meas.Eval(context).tolist())
        discrete_state.get_mutable_vector(self._state).SetFromVector(st.vector)
        return EventStatus.Succeeded()

    def _advance(self, st, t, u):
        """One sample on a typed state ``st`` (in place); u the measurement list."""
        h = t - st.t
        d0, d1, d2, pitch, yaw, roll = u

        # the preprocessor: reprojection with Lambda at the sample's start (deviation 4), the
        # expected drift (deviation 1), Lambda at the sample's end (deviation 3)
        dv_L = quat_rotate_xyz(tuple(st.Lambda.tolist()), d0, d1, d2)
        o0, o1, o2 = _drift_increment(d0, d1, d2, h, self._coeffs)
        e = tuple(st.eps_hat.tolist())
        e = (e[0] + o0, e[1] + o1, e[2] + o2)
        so = tuple(st.sum_dOmega.tolist())
        so = (so[0] + o0, so[1] + o1, so[2] + o2)
        lam = quat_from_rotation_vector_xyz(*e)

        # the navigation block: accumulate, and solve the equations once a cycle (deviation 5)
        p, v, cycle_end = navigation_block_xyz(st, dv_L, h, t, self._n_per_cycle, self._onboard)
        if cycle_end:
            so = _ZERO3

        # the attitude and body rate for the autopilot (deviation 6)
        q = quat_multiply_xyz(lam, _quat_of_pitch_yaw_roll(pitch, yaw, roll))
        n = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        q = (q[0] * n, q[1] * n, q[2] * n, q[3] * n)
        if st.has_attitude != 0.0:
            r = _relative_rotation_vector(tuple(st.q_LB.tolist()), q)
            w = (r[0] / h, r[1] / h, r[2] / h)
        else:
            w = _ZERO3

        st.t = t
        st.samples += 1.0
        st.p_L = p
        st.v_L = v
        st.q_LB = q
        st.w_IB_B = w
        st.has_attitude = 1.0
        st.eps_hat = e
        st.Lambda = lam
        st.sum_dOmega = so

    def _calc_nav_solution(self, context, output):
        st = NavigatorState(context.get_discrete_state(self._state).get_value())
        output.set_value(msg.NavSolution.make(st.t, st.p_L, st.v_L, st.q_LB, st.w_IB_B,
                                              source="gsp"))
