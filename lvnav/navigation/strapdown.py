"""The strapdown inertial navigation algorithm (SINS) in the launch frame L: plain functions and
the :class:`StrapdownNavigator` system (seed paper, section III, "The Algorithm for Solving a
Navigation Task when a Strapdown Inertial Navigation System (SINS) is Used").

The paper's SINS equations, solved in the inertial launch frame L (its INCS):

    dLambda/dt = 1/2 [E'] lambda,   n_INCS = C n_OMS,   dV/dt = n + g(X),   dX/dt = V

with Lambda = q_LB the attitude quaternion, C = R_LB its direction-cosine matrix, n the
specific force ("apparent acceleration") and g(X) the onboard gravity of
:class:`lvnav.navigation.onboard_model.OnboardModel` (INCS -> ICS -> EGCS). Since L is inertial
there is no transport rate or Coriolis term: a navigator started on the pad sees the pad move in
L with the Earth's rotation.

The inputs are the IMU's raw increments of one sample of length h (``IMU_INCREMENTS``):
``dv_B = int n_B dt`` and ``dtheta_B = int w_IB_B dt``, both integrated in the *moving* body axes
(S = B nominally). Deviations from the printed formulas (DESIGN section 5), each named where it
is implemented:

1. Attitude: the paper integrates dLambda/dt = 1/2 [E'] lambda, whose printed matrix [E'] has no
   consistent skew structure. Here it stands for the standard kinematics dq/dt = 1/2 q (x) (0, w),
   integrated exactly over one sample by the rotation vector: q_k = q_{k-1} (x) q(phi_k), with
   the two-sample coning correction phi_k = dtheta_k + 1/12 dtheta_{k-1} x dtheta_k (Savage,
   "Strapdown inertial navigation integration algorithm design, part 1", JGCD 21(1), 1998,
   eq. (37) with the previous-sample form of the coning term).
2. Reprojection: n_INCS = C n_OMS is applied to increments, not rates, so the rotation of the
   body within a sample matters: dv_L = C_{k-1} (dv + 1/2 dtheta x dv + 1/12 (dtheta_{k-1} x dv
   + dv_{k-1} x dtheta)), with C_{k-1} the attitude at the start of the sample (Savage part 1,
   the velocity rotation and the previous-sample sculling terms).
3. Gravity: the paper takes g(X) at the position "calculated in the previous cycle" (first
   order). Here g is evaluated at the predicted midpoint of the step,
   X_mid = X + V dt/2 + dW dt/8, at t + dt/2, and velocity and position are
   V+ = V + dW + g_mid dt,  X+ = X + V dt + dS + 1/2 g_mid dt^2,
   second order in dt (dW = sum dv_L, dS = its integral over the step; with one sample per
   step dS = dW dt/2, so X+ = X + (V + V+) dt/2, the trapezoidal rule).
4. Orientation angles: the printed arcsin forms (3) are garbled; :func:`orientation_angles` uses
   :func:`lvnav.frames.pitch_yaw_roll_from_rotmat`, atan2 forms.

The hot path is written in plain float arithmetic (DESIGN section 11): a numpy call on a
3-vector costs more than the arithmetic.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from lvnav import messages as msg
from lvnav.frames import (
    cross_xyz,
    pitch_yaw_roll_from_rotmat,
    quat_from_rotation_vector_xyz,
    quat_multiply_xyz,
    quat_rotate_xyz,
    quat_to_rotmat,
    w_IE_I,
)
from lvnav.navigation.ekf import compensate_increments, correct_attitude
from lvnav.navigation.onboard_model import OnboardModel

_ZERO3 = (0.0, 0.0, 0.0)

# --- plain float kernels ------------------------------------------------------------------


def attitude_update_xyz(q, dtheta, dtheta_prev):
    """q (x) q(phi), phi = dtheta + dtheta_prev x dtheta / 12, normalized; tuples of floats."""
    c = cross_xyz(dtheta_prev, dtheta)
    p0 = dtheta[0] + c[0] / 12.0
    p1 = dtheta[1] + c[1] / 12.0
    p2 = dtheta[2] + c[2] / 12.0
    r0, r1, r2, r3 = quat_multiply_xyz(q, quat_from_rotation_vector_xyz(p0, p1, p2))
    n = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
    return (r0 * n, r1 * n, r2 * n, r3 * n)


def velocity_increment_L_xyz(q_prev, dv, dtheta, dv_prev, dtheta_prev):
    """R(q_prev) (dv + dtheta x dv / 2 + (dtheta_prev x dv + dv_prev x dtheta) / 12)."""
    rot = cross_xyz(dtheta, dv)
    s1 = cross_xyz(dtheta_prev, dv)
    s2 = cross_xyz(dv_prev, dtheta)
    return quat_rotate_xyz(q_prev,
                           dv[0] + 0.5 * rot[0] + (s1[0] + s2[0]) / 12.0,
                           dv[1] + 0.5 * rot[1] + (s1[1] + s2[1]) / 12.0,
                           dv[2] + 0.5 * rot[2] + (s1[2] + s2[2]) / 12.0)


def translational_step_xyz(p, v, dW, dS, dt, t, onboard: OnboardModel):
    """Deviation 3 of the module docstring; returns (p+, v+, g_mid), tuples of floats."""
    h = 0.5 * dt
    e = 0.125 * dt
    gx, gy, gz = onboard.gravity_L_xyz(p[0] + v[0] * h + dW[0] * e, p[1] + v[1] * h + dW[1] * e,
                                       p[2] + v[2] * h + dW[2] * e, t + h)
    hh = h * dt
    p_new = (p[0] + v[0] * dt + dS[0] + gx * hh,
             p[1] + v[1] * dt + dS[1] + gy * hh,
             p[2] + v[2] * dt + dS[2] + gz * hh)
    v_new = (v[0] + dW[0] + gx * dt, v[1] + dW[1] + gy * dt, v[2] + dW[2] + gz * dt)
    return p_new, v_new, (gx, gy, gz)


def navigation_block_xyz(st, dv_L, h, t, n_per_cycle, onboard: OnboardModel):
    """The navigation block of an INS on one sample's specific-force increment dv_L (m/s, in
    L): accumulate it over the navigation cycle (dW, and its integral dS), solve the equations
    once a cycle (:func:`translational_step_xyz`), and between cycles carry the cycle's start
    forward with the accumulated increments and the last gravity. The same block serves the
    strapdown and the platform navigators (the paper's "navigation block").

    Args:
        st: the navigator's typed state (fields ``t_cycle, p_cycle_L, v_cycle_L, dW_L, dS_L,
            g_hold_L, n_cycle``), updated in place but for p_L and v_L.
        dv_L, h, t: the sample's increment, length (s) and end time (s).

    Returns:
        (p_L, v_L, cycle_end): the solution at t, tuples of floats, and whether a cycle ended.
    """
    W = tuple(st.dW_L.tolist())
    S = tuple(st.dS_L.tolist())
    S = (S[0] + (W[0] + 0.5 * dv_L[0]) * h, S[1] + (W[1] + 0.5 * dv_L[1]) * h,
         S[2] + (W[2] + 0.5 * dv_L[2]) * h)
    W = (W[0] + dv_L[0], W[1] + dv_L[1], W[2] + dv_L[2])
    n_cycle = st.n_cycle + 1.0
    t_cycle = float(st.t_cycle)
    p_c = tuple(st.p_cycle_L.tolist())
    v_c = tuple(st.v_cycle_L.tolist())
    if n_cycle >= n_per_cycle:
        p, v, g = translational_step_xyz(p_c, v_c, W, S, t - t_cycle, t_cycle, onboard)
        st.p_cycle_L = p
        st.v_cycle_L = v
        st.g_hold_L = g
        st.dW_L = _ZERO3
        st.dS_L = _ZERO3
        st.n_cycle = 0.0
        st.t_cycle = t
        return p, v, True
    g = tuple(st.g_hold_L.tolist())
    tau = t - t_cycle
    k = 0.5 * tau * tau
    p = (p_c[0] + v_c[0] * tau + S[0] + g[0] * k, p_c[1] + v_c[1] * tau + S[1] + g[1] * k,
         p_c[2] + v_c[2] * tau + S[2] + g[2] * k)
    v = (v_c[0] + W[0] + g[0] * tau, v_c[1] + W[1] + g[1] * tau, v_c[2] + W[2] + g[2] * tau)
    st.dW_L = W
    st.dS_L = S
    st.n_cycle = n_cycle
    return p, v, False


def _floats(a, n):
    a = np.asarray(a, dtype=float).reshape(n)
    return tuple(float(x) for x in a)


def _prev_pair(prev):
    if prev is None:
        return _ZERO3, _ZERO3
    dv_prev, dtheta_prev = prev
    return _floats(dv_prev, 3), _floats(dtheta_prev, 3)


# --- public plain functions ---------------------------------------------------------------


def attitude_update(q_LB, dtheta_B, dtheta_prev_B=None):
    """The attitude after one IMU sample: q_LB (x) q(phi), normalized (deviation 1).

    Args:
        q_LB: attitude at the start of the sample, scalar-first unit quaternion (4,).
        dtheta_B: this sample's angle increment, rad (3,), integrated in the moving body axes.
        dtheta_prev_B: the previous sample's angle increment, rad (3,); None or zeros at the
            first sample (no coning correction).

    Returns:
        q_LB at the end of the sample (4,). The rotation vector is
        phi = dtheta + 1/12 dtheta_prev x dtheta (two-sample coning correction) and q(phi) is
        exact: (cos(|phi|/2), sin(|phi|/2) phi/|phi|). L is inertial, so no frame-rate term.
    """
    dtheta_prev = _ZERO3 if dtheta_prev_B is None else _floats(dtheta_prev_B, 3)
    return np.array(attitude_update_xyz(_floats(q_LB, 4), _floats(dtheta_B, 3), dtheta_prev))


def velocity_increment_L(q_LB_prev, dv_B, dtheta_B, dv_prev_B=None, dtheta_prev_B=None):
    """One sample's specific-force velocity increment in L, m/s (3,) (deviation 2).

    dv_L = C(q_LB_prev) (dv + dv_rot + dv_scul), with the rotation compensation
    dv_rot = 1/2 dtheta x dv and the sculling compensation
    dv_scul = 1/12 (dtheta_prev x dv + dv_prev x dtheta).

    Args:
        q_LB_prev: attitude at the *start* of the sample (4,).
        dv_B, dtheta_B: this sample's increments, m/s and rad (3,), in the moving body axes.
        dv_prev_B, dtheta_prev_B: the previous sample's increments; None (zeros) at the first.
    """
    dv_prev = _ZERO3 if dv_prev_B is None else _floats(dv_prev_B, 3)
    dtheta_prev = _ZERO3 if dtheta_prev_B is None else _floats(dtheta_prev_B, 3)
    return np.array(velocity_increment_L_xyz(_floats(q_LB_prev, 4), _floats(dv_B, 3),
                                          _floats(dtheta_B, 3), dv_prev, dtheta_prev))


def translational_step(p_L, v_L, dW_L, dS_L, dt_s, onboard: OnboardModel, *, t_s):
    """The paper's dV/dt = n + g(X), dX/dt = V over one navigation step (deviation 3).

    Args:
        p_L, v_L: position (m) and inertial velocity (m/s) in L at the start of the step, t_s.
        dW_L: sum of the step's specific-force velocity increments in L, m/s (3,).
        dS_L: their integral over the step, m (3,): sum over samples of (W_before + dv_L/2) h.
        dt_s: the step's length, s.
        onboard: the onboard model giving g(X).
        t_s: time at the start of the step, s from lift-off (the sidereal angle of EGCS).

    Returns:
        (p_L, v_L, g_mid_L): the position and velocity at t_s + dt_s and the gravity used.
    """
    p, v, g = translational_step_xyz(_floats(p_L, 3), _floats(v_L, 3), _floats(dW_L, 3),
                                  _floats(dS_L, 3), float(dt_s), float(t_s), onboard)
    return np.array(p), np.array(v), np.array(g)


def navigation_step(p_L, v_L, q_LB, dv_B, dtheta_B, prev, dt_s, onboard: OnboardModel, *, t_s):
    """One full SINS step over one IMU sample: attitude, reprojection, velocity, position.

    Args:
        p_L, v_L, q_LB: the solution at t_s (m, m/s in L; attitude B to L).
        dv_B, dtheta_B: the sample's increments (m/s, rad) in the moving body axes.
        prev: (dv_prev_B, dtheta_prev_B) of the previous sample, or None at the first.
        dt_s: the sample's length, s.
        onboard: the onboard model giving g(X).
        t_s: time at the start of the sample, s from lift-off.

    Returns:
        (p_L, v_L, q_LB) at t_s + dt_s. The velocity increment uses the attitude at the start
        of the sample; the translational step has dW = dv_L, dS = dv_L dt/2 (trapezoidal).
    """
    st = NavigatorState.zeros()
    st.p_L = st.p_cycle_L = p_L
    st.v_L = st.v_cycle_L = v_L
    st.q_LB = q_LB
    st.t_cycle = t_s
    st.dv_prev_B, st.dtheta_prev_B = _prev_pair(prev)
    StrapdownMechanization(onboard).advance(st, _floats(dv_B, 3), _floats(dtheta_B, 3),
                                            float(t_s) + float(dt_s), float(dt_s))
    return st.p_L.copy(), st.v_L.copy(), st.q_LB.copy()


def orientation_angles(q_LB):
    """The paper's orientation angles (pitch, yaw, roll), rad, of q_LB (deviation 4).

    The paper's C is R_LB; the angles are those of :func:`lvnav.frames.rotmat_from_pitch_yaw_roll`
    (pitch about Z_L, then yaw, then roll about X_B), by atan2.
    """
    return pitch_yaw_roll_from_rotmat(quat_to_rotmat(np.asarray(q_LB, dtype=float)))


# --- the system -----------------------------------------------------------------------------

MECHANIZATION_FIELDS = (
    ("dv_prev_B", 3, "m/s"),  # the last sample's increments (coning, sculling)
    ("dtheta_prev_B", 3, "rad"),
    ("t_cycle", 1, "s"),  # start of the current navigation cycle
    ("p_cycle_L", 3, "m"),  # the solution at t_cycle
    ("v_cycle_L", 3, "m/s"),
    ("dW_L", 3, "m/s"),  # specific-force velocity increment accumulated in the cycle
    ("dS_L", 3, "m"),  # its integral over the cycle so far
    ("g_hold_L", 3, "m/s^2"),  # gravity for the between-cycle propagation
    ("n_cycle", 1, "1"),  # samples accumulated in the current cycle
)
"""The strapdown mechanization's own state fields (:class:`StrapdownMechanization`)."""

NAVIGATOR_STATE = msg.VectorLayout(
    "StrapdownNavigatorState",
    [
        ("t", 1, "s"),  # time of the last consumed IMU sample (the start time before any)
        ("samples", 1, "1"),  # IMU samples consumed
        ("p_L", 3, "m"),  # published position, at t
        ("v_L", 3, "m/s"),  # published inertial velocity, at t
        ("q_LB", 4, "1"),  # attitude, at t
        ("w_IB_B", 3, "rad/s"),  # mean body rate over the last sample, dtheta / h
        *MECHANIZATION_FIELDS,
    ],
)
"""Discrete state of :class:`StrapdownNavigator` (one vector)."""

NavigatorState = NAVIGATOR_STATE.typed()
"""Typed views of :data:`NAVIGATOR_STATE`."""



class StrapdownMechanization:
    """The SINS algorithm of this module on one IMU sample, on a navigator's typed state.

    The one strapdown step of lvnav: :class:`StrapdownNavigator` and the integrated strapdown
    navigator (:mod:`lvnav.navigation.integrated`) both fly it. Its state fields
    (:attr:`fields`, beside the INS solution t, p_L, v_L, q_LB, w_IB_B) are the last sample's
    increments and the navigation block's cycle (:func:`navigation_block_xyz`).

    Args:
        onboard: the onboard model giving g(X).
        n_per_cycle: IMU samples per navigation-equation step (1: every sample).
        aiding_until_s: before this time the pad's known altitude holds the vertical channel
            at each navigation step (-inf: never).
    """

    platform = False
    fields = MECHANIZATION_FIELDS

    def __init__(self, onboard: OnboardModel, n_per_cycle: int = 1,
                 aiding_until_s: float = -math.inf):
        self.onboard = onboard
        self.n_per_cycle = int(n_per_cycle)
        self.aiding_until_s = float(aiding_until_s)

    def initialize(self, st, t0_s: float, p0_L, v0_L) -> None:
        """The cycle's fields at the start time t0_s."""
        st.t_cycle = t0_s
        st.p_cycle_L = p0_L
        st.v_cycle_L = v0_L
        st.g_hold_L = self.onboard.gravity_L(np.asarray(p0_L, dtype=float), t0_s)

    def advance(self, st, dv, dtheta, t: float, h: float):
        """One sample of increments dv (m/s), dtheta (rad) in B (3 floats each) of length h
        ending at t: attitude (deviation 1), reprojection (deviation 2) and the navigation
        block (deviation 3). Sets p_L, v_L, q_LB, w_IB_B; returns the sample's dv_L (m/s)."""
        q = tuple(st.q_LB.tolist())
        dv_prev = tuple(st.dv_prev_B.tolist())
        dtheta_prev = tuple(st.dtheta_prev_B.tolist())
        dv_L = velocity_increment_L_xyz(q, dv, dtheta, dv_prev, dtheta_prev)
        p, v, cycle_end = navigation_block_xyz(st, dv_L, h, t, self.n_per_cycle, self.onboard)
        if cycle_end and t < self.aiding_until_s:
            p, v = (tuple(a.tolist()) for a in self.onboard.pad_vertical_aiding(p, v, t))
            st.p_cycle_L = p
            st.v_cycle_L = v
        st.p_L = p
        st.v_L = v
        st.q_LB = attitude_update_xyz(q, dtheta, dtheta_prev)
        st.w_IB_B = (dtheta[0] / h, dtheta[1] / h, dtheta[2] / h)
        st.dv_prev_B = dv
        st.dtheta_prev_B = dtheta
        return dv_L

    def step(self, st, u, t: float, t_last: float, h: float):
        """The integration filter's sample: the IMU increments u (6,) compensated by the fed-back
        bias and g-sensitivity estimates in st (:func:`lvnav.navigation.ekf.
        compensate_increments`), then :meth:`advance`."""
        dv, dtheta = compensate_increments(u[:3], u[3:6], st.b_a_B, st.b_g_B, h, st.k_g_B)
        return self.advance(st, dv, dtheta, t, h)

    def correct(self, st, dp_L, dv_L, phi_L) -> None:
        """Apply estimated errors (truth minus estimate): p_L += dp, v_L += dv (the cycle's start
        moves so that p at t moves by dp), q_LB = q(phi) (x) q_LB."""
        tau = st.t - st.t_cycle
        st.p_L = st.p_L + dp_L
        st.v_L = st.v_L + dv_L
        st.p_cycle_L = st.p_cycle_L + (dp_L - dv_L * tau)
        st.v_cycle_L = st.v_cycle_L + dv_L
        st.q_LB = correct_attitude(st.q_LB, phi_L)

    @staticmethod
    def mid_step_attitude(q0, q1) -> np.ndarray:
        """R_LB at the middle of a covariance step from its end attitudes (the shorter way):
        the sensor axes of the step's mean specific force."""
        qm = q0 + q1 if float(q0 @ q1) >= 0.0 else q1 - q0
        return quat_to_rotmat(qm / np.linalg.norm(qm))


def samples_per_cycle(period_s: float, cycle_s: float, name: str = "navigation_period_s") -> int:
    """Sensor samples per cycle of ``cycle_s`` (a navigation-equation step, a covariance step);
    ValueError naming ``name`` unless cycle_s is a whole number of sample periods period_s."""
    ratio = cycle_s / period_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise ValueError(f"{name} = {cycle_s} is not a whole number of sample periods "
                         f"{period_s}")
    return int(n)


class InertialNavigatorSystem(LeafSystem):
    """What the free inertial navigators' systems share (:class:`StrapdownNavigator`,
    :class:`lvnav.navigation.platform.PlatformNavigator`): their onboard model, samples per
    navigation cycle and one discrete state vector, its typed view ``_View``, and the accessors.
    A subclass sets ``_onboard``, ``_n_per_cycle``, ``_x0`` and ``_state``."""

    _View = None

    @property
    def onboard(self) -> OnboardModel:
        return self._onboard

    @property
    def samples_per_cycle(self) -> int:
        """Sensor samples per navigation-equation step (1: every sample)."""
        return self._n_per_cycle

    def initial_state(self) -> np.ndarray:
        """The discrete state at t0_s (the navigator's ``NAVIGATOR_STATE`` layout), a copy."""
        return self._x0.copy()

    def state_vector(self, context) -> np.ndarray:
        """This system's discrete state in ``context`` (its ``NAVIGATOR_STATE``), a copy."""
        return np.array(context.get_discrete_state(self._state).get_value())

    def samples_consumed(self, context) -> int:
        """The number of sensor samples consumed so far."""
        return int(self._View(context.get_discrete_state(self._state).get_value()).samples)


class StrapdownNavigator(InertialNavigatorSystem):
    """The SINS navigation algorithm: attitude, velocity and position in L from IMU increments.

    .. pydrake_system::

        name: StrapdownNavigator
        input_ports:
        - imu_measurement
        output_ports:
        - nav_solution

    Ports (contracts in :mod:`lvnav.messages`):
        imu_measurement: ``IMU_INCREMENTS`` (6): the StrapdownImu's ``measurement``, the last
            sample's dv_S (m/s) and dtheta_S (rad), used as dv_B, dtheta_B (S = B nominal).
        nav_solution: abstract ``NavSolution`` at the time of the last consumed sample,
            ``source = "sins"``, no covariance: p_L, v_L, q_LB and w_IB_B = dtheta / h. It is
            computed from the discrete state only (no direct feedthrough), so the closed loop
            has no algebraic loop.

    Algorithm: the module's functions (deviations 1 to 3 there). At every IMU sample the attitude
    is updated (:func:`attitude_update`) and the sample's velocity increment is reprojected to L
    with the attitude at the sample's start (:func:`velocity_increment_L`) and accumulated
    (dW, and its integral dS). Every N = navigation_period_s / period_s samples the navigation
    equations are solved once (:func:`translational_step`, the onboard g(X) at the step's
    midpoint). N = 1 (default, 100 Hz) is :func:`navigation_step` at every sample. With the
    paper's 1 Hz (N = 100 at 100 Hz) the attitude is still integrated at the IMU rate, from
    each sample's increments (coning needs it), and between the 1 Hz steps the published p, v
    are those of the cycle's start carried forward with the accumulated dW, dS and the gravity
    of the previous step: p = p_c + v_c tau + dS + g tau^2 / 2, v = v_c + dW + g tau, so every
    field of nav_solution is valid at its t_s in both modes. The cycles start at the start time
    t0_s (integer seconds when t0_s is).

    Timing contract (DESIGN section 10): the navigator's periodic *discrete* update has the IMU's
    period and offset, so its instants are bitwise equal to the IMU's; the IMU's update is
    *unrestricted*, and Drake runs every unrestricted update of an instant before the discrete
    ones, so the navigator reads that instant's fresh sample. Each sample is consumed exactly once:
    the state keeps the time of the last consumed sample, an event at or before it (the
    zero-length IMU sample at the start instant) is skipped, and the sample's length is the time
    since it (the IMU's own definition of its sample, so a start off the IMU's grid is right).
    The count of consumed samples is in the state (``samples``). A producer with a discrete
    update would be read one sample late; build the IMU and the navigator with the same
    ``period_s`` and ``offset_s``.

    Initial state: the solution (p_L, v_L, q_LB) at the start time t0_s, given at construction
    (the truth at the start, or the pad position and velocity of
    :meth:`lvnav.navigation.onboard_model.OnboardModel.pad_state_L` with the attitude of the
    alignment: :meth:`on_pad`). Before lift-off it navigates like in flight: the pad moves in
    the inertial L at the Earth's rotation, and the IMU senses the plumb-line specific force.
    t0_s must be the instant the IMU latched its first sample (the simulation's start).

    Pad aiding: a free inertial vertical channel is unstable (time constant sqrt(r / 2 g), about
    9.5 min); with ``vertical_aiding_until_s`` the pad's known altitude holds it until then
    (lift-off), leaving the horizontal channels free. The paper's SINS starts a few seconds
    before lift-off, where it makes no difference; a long pad hold needs it.

    Assumptions and limitations: S = B (no IMU mounting matrix or lever arm compensation); no
    compensation of the IMU's errors (the integration filter's job); the onboard model's
    gravity (J2 by default) against the truth's J2..J4; the coning and sculling algorithms
    are the two-sample (previous-sample) forms, exact for constant rates and forces.

    Paper: section III, "The Algorithm for Solving a Navigation Task when a SINS is Used" (the
    motion equations, matrix C, reprojection n_INCS = C n_OMS, g(X) via INCS -> ICS -> EGCS).
    """

    _View = NavigatorState

    def __init__(self, onboard: OnboardModel, p0_L, v0_L, q0_LB, t0_s: float,
                 period_s: float = 0.01, offset_s: float | None = None,
                 navigation_period_s: float | None = None, w0_IB_B=None,
                 vertical_aiding_until_s: float | None = None):
        """
        Args:
            onboard: the onboard model (gravity g(X) and the frame transforms).
            p0_L, v0_L: position (m) and inertial velocity (m/s) in L at t0_s.
            q0_LB: attitude at t0_s, scalar-first quaternion B to L (normalized here).
            t0_s: the start time, s from lift-off (the IMU's first latch).
            period_s: the IMU sample period, s (the IMU's ``period_s``).
            offset_s: the IMU's first sample instant, s (the IMU's ``offset_s``); default t0_s.
            navigation_period_s: the navigation-equation step, s, a whole multiple of period_s;
                default period_s (every sample). 1.0 gives the paper's 1 Hz.
            w0_IB_B: the body rate published before the first sample, rad/s; default zero.
            vertical_aiding_until_s: before this time (s from lift-off) the vertical channel is
                aided by the pad's known altitude at every navigation step
                (:meth:`OnboardModel.pad_vertical_aiding`): the vehicle is on the pad. None
                (default): never; 0.0 aids during a pad hold.
        """
        super().__init__()
        if not period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {period_s}")
        nav_period = period_s if navigation_period_s is None else navigation_period_s
        self._n_per_cycle = samples_per_cycle(period_s, nav_period)
        self._onboard = onboard
        self._period_s = float(period_s)
        self._t0_s = float(t0_s)
        self._aiding_until_s = (-math.inf if vertical_aiding_until_s is None
                                else float(vertical_aiding_until_s))
        offset = self._t0_s if offset_s is None else float(offset_s)

        self._mechanization = StrapdownMechanization(onboard, self._n_per_cycle,
                                                     self._aiding_until_s)
        q0 = np.asarray(q0_LB, dtype=float)
        st = NavigatorState.zeros()
        st.t = t0_s
        st.p_L = p0_L
        st.v_L = v0_L
        st.q_LB = q0 / np.linalg.norm(q0)
        st.w_IB_B = np.zeros(3) if w0_IB_B is None else w0_IB_B
        self._mechanization.initialize(st, self._t0_s, p0_L, v0_L)
        x0 = st.vector
        self._x0 = x0

        self._imu = self.DeclareVectorInputPort("imu_measurement", msg.IMU_INCREMENTS.size)
        self._state = self.DeclareDiscreteState(x0)
        self._nav = self.DeclareAbstractOutputPort(
            "nav_solution", lambda: AbstractValue.Make(msg.NAV_INVALID), self._calc_nav_solution,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, offset, self._update)

    @classmethod
    def on_pad(cls, onboard: OnboardModel, q0_LB, t0_s: float, **kwargs) -> StrapdownNavigator:
        """A navigator started at rest on the pad at t0_s with the attitude q0_LB (alignment).

        Position and velocity are the pad's in L (``onboard.pad_state_L(t0_s)``), the initial
        published body rate the Earth's rate in B.
        """
        p0, v0 = onboard.pad_state_L(t0_s)
        R_LB = quat_to_rotmat(np.asarray(q0_LB, dtype=float) / np.linalg.norm(q0_LB))
        w_IE_L = onboard.frame.v_L_from_I(w_IE_I)
        return cls(onboard, p0, v0, q0_LB, t0_s, w0_IB_B=R_LB.T @ w_IE_L, **kwargs)

    # -- events and outputs -------------------------------------------------------------

    def _update(self, context, discrete_state):
        st = NavigatorState(np.array(context.get_discrete_state(self._state).get_value()))
        t = context.get_time()
        t_last = float(st.t)
        if t <= t_last:
            return EventStatus.DidNothing()  # the zero-length sample at the start instant
        u = self._imu.Eval(context)
        self._mechanization.advance(st, (float(u[0]), float(u[1]), float(u[2])),
                                    (float(u[3]), float(u[4]), float(u[5])), t, t - t_last)
        st.t = t
        st.samples += 1.0
        discrete_state.get_mutable_vector(self._state).SetFromVector(st.vector)
        return EventStatus.Succeeded()

    def _calc_nav_solution(self, context, output):
        st = NavigatorState(context.get_discrete_state(self._state).get_value())
        output.set_value(msg.NavSolution.make(st.t, st.p_L, st.v_L, st.q_LB, st.w_IB_B,
                                              source="sins"))
