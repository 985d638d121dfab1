"""The SINS algorithm: the plain functions against closed forms, and the StrapdownNavigator
system's ports, timing contract and agreement with the plain functions.

References (each test names its own):
- constant rate about a fixed axis: the exact rotation q0 (x) q(axis, |w| t);
- coning (w_B = Omega (cos a - 1, -sin a sin Omega t, sin a cos Omega t), the attitude
  R_x(Omega t) R_y(a) R_x(-Omega t)): the coning drift of the uncorrected rotation-vector sum,
  1/2 sin^2 a (x - sin x) per sample (x = Omega h), and the residual of the two-sample
  correction, sin^2 a (1/2 (x - sin x) - 1/3 sin^2(x/2) sin x) per sample (derived by the same
  integral; Savage, JGCD 21(1) 1998, gives its leading term x^5 / 60);
- constant rate and constant specific force in B: the integral R0 int exp(t [w]x) dt f in
  closed form; sculling (angular oscillation about X_B in phase with a specific force along
  Y_B): the rectified velocity A J1(theta0) T (Bessel);
- a circular Kepler orbit (central gravity) in closed form, and the J2 orbit integrated by
  DOP853 at rtol 1e-13 with the same onboard gravity; the pad at rest on the rotating Earth;
- DESIGN section 10 for the update order (an unrestricted producer is seen fresh by a discrete
  consumer at the same instant; a discrete producer one sample late).
"""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from scipy.integrate import solve_ivp
from scipy.special import j1

from lvnav import messages as msg
from lvnav.earth import A_M, GM_M3_S2, OMEGA_E_RAD_S
from lvnav.frames import (
    LaunchFrame,
    quat_conjugate,
    quat_from_axis_angle,
    quat_multiply,
    quat_to_rotmat,
    rotation_vector_from_quat,
    rotmat_from_pitch_yaw_roll,
    rotmat_to_quat,
)
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.strapdown import (
    NAVIGATOR_STATE,
    StrapdownNavigator,
    attitude_update,
    navigation_step,
    orientation_angles,
    translational_step,
    velocity_increment_L,
)
from lvnav.sensors.strapdown_imu import StrapdownImu

H = 0.01  # s: the IMU period
T0 = -0.5  # s: a start on the pad before lift-off
KOUROU = (math.radians(5.236), math.radians(-52.775), 0.0, math.radians(20.0), 1.3)
FRAME = LaunchFrame.from_site(*KOUROU)
ONBOARD = OnboardModel(FRAME)


def _angle_between(q_a, q_b):
    return float(np.linalg.norm(rotation_vector_from_quat(quat_multiply(q_a, quat_conjugate(q_b)))))


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


# --- attitude -------------------------------------------------------------------------------


@pytest.mark.parametrize("rate_rad_s", [0.01, 1.0, 30.0])
@pytest.mark.parametrize("coning_term", [False, True])
def test_constant_rate_is_the_exact_rotation(rate_rad_s, coning_term):
    """1000 steps of a constant rate about a fixed axis equal q0 (x) q(axis, |w| N h) to 1e-12
    (30 rad/s: 0.3 rad per step, far from small angles; the coning term vanishes)."""
    axis = np.array([0.3, -0.5, 0.8])
    dtheta = axis / np.linalg.norm(axis) * rate_rad_s * H
    q0 = quat_from_axis_angle([1.0, 2.0, -1.0], 0.4)
    q = q0
    for _ in range(1000):
        q = attitude_update(q, dtheta, dtheta if coning_term else None)
    exact = quat_multiply(q0, quat_from_axis_angle(axis, rate_rad_s * 1000 * H))
    assert _angle_between(q, exact) < 1e-12
    assert abs(np.linalg.norm(q) - 1.0) < 1e-15


def _coning(f_hz, alpha, n):
    Om = 2.0 * math.pi * f_hz
    c, s = math.cos(alpha), math.sin(alpha)
    t = np.arange(n + 1) * H
    dtheta = np.column_stack([Om * (c - 1.0) * H * np.ones(n), s * np.diff(np.cos(Om * t)),
                              s * np.diff(np.sin(Om * t))])

    def q_true(tk):
        return quat_multiply(quat_multiply(quat_from_axis_angle([1, 0, 0], Om * tk),
                                           quat_from_axis_angle([0, 1, 0], alpha)),
                             quat_from_axis_angle([1, 0, 0], -Om * tk))

    return dtheta, q_true


def test_coning_rate_is_the_rate_of_the_coning_attitude():
    """The reference itself: the rate of R_x(Om t) R_y(a) R_x(-Om t), by central differences of
    the attitude, is Omega (cos a - 1, -sin a sin Om t, sin a cos Om t), whose integral over each
    sample gives the increments used."""
    Om, a, eps = 4.0 * math.pi, 0.05, 1e-6
    _, q_true = _coning(2.0, a, 1)
    for t in (0.0, 0.13, 0.71):
        dq = quat_multiply(quat_conjugate(q_true(t - eps)), q_true(t + eps))
        w = rotation_vector_from_quat(dq) / (2.0 * eps)
        expected = Om * np.array([math.cos(a) - 1.0, -math.sin(a) * math.sin(Om * t),
                                  math.sin(a) * math.cos(Om * t)])
        np.testing.assert_allclose(w, expected, rtol=0, atol=1e-7 * Om)


@pytest.mark.parametrize("f_hz, alpha", [(2.0, 0.05), (5.0, 0.02)])
def test_coning_drift_and_its_correction(f_hz, alpha):
    """10 s of coning at 100 Hz: without the correction the drift is the closed form
    1/2 sin^2 a (x - sin x) per sample about the cone axis; with it, the residual closed form
    (first sample uncorrected, then the two-sample residual), and at least 20 times smaller."""
    n = 1000
    dtheta, q_true = _coning(f_hz, alpha, n)
    s2 = math.sin(alpha) ** 2
    x = 2.0 * math.pi * f_hz * H
    per_sample_raw = 0.5 * s2 * (x - math.sin(x))
    per_sample_corrected = s2 * (0.5 * (x - math.sin(x)) - math.sin(0.5 * x) ** 2 * math.sin(x) / 3)
    errors = {}
    for corrected in (False, True):
        q = q_true(0.0)
        prev = None
        for k in range(n):
            q = attitude_update(q, dtheta[k], prev)
            prev = dtheta[k] if corrected else None
        q_end = q_true(n * H)
        errors[corrected] = rotation_vector_from_quat(quat_multiply(q, quat_conjugate(q_end)))
    # the drift is about the cone's axis X_L, the estimate lagging
    assert errors[False][0] == pytest.approx(-n * per_sample_raw, rel=1e-4)
    expected = per_sample_raw + (n - 1) * per_sample_corrected
    assert errors[True][0] == pytest.approx(-expected, rel=0.06)
    assert np.linalg.norm(errors[False]) > 20.0 * np.linalg.norm(errors[True])


def test_orientation_angles_round_trip():
    for pitch, yaw, roll in ((math.pi / 2, 0.0, 0.0), (1.2, -0.3, 2.5), (-2.0, 1.2, -0.7)):
        q = rotmat_to_quat(rotmat_from_pitch_yaw_roll(pitch, yaw, roll))
        np.testing.assert_allclose(orientation_angles(q), (pitch, yaw, roll), atol=1e-12)


# --- velocity -------------------------------------------------------------------------------


def test_constant_rate_and_specific_force_in_body_axes():
    """w = const, f_B = const over 5 s: the sum of velocity_increment_L equals the closed form
    R0 [T I + (1 - cos wT)/w^2 [w] + (wT - sin wT)/w^3 [w]^2] f within the second-order
    truncation bound (w h)^2 / 6 |f| T, converging as h^2; the sculling term is zero here."""
    w = np.array([0.3, -1.2, 1.5])
    wn = np.linalg.norm(w)
    f = np.array([9.0, 1.0, -2.0])
    T = 5.0
    q0 = quat_from_axis_angle([1.0, 2.0, 3.0], 0.7)
    K = _skew(w)
    exact = quat_to_rotmat(q0) @ (T * np.eye(3) + (1.0 - math.cos(wn * T)) / wn**2 * K
                                  + (wn * T - math.sin(wn * T)) / wn**3 * K @ K) @ f
    errors = []
    for h in (0.01, 0.005):
        q, v, prev = q0, np.zeros(3), (None, None)
        for _ in range(int(round(T / h))):
            v += velocity_increment_L(q, f * h, w * h, *prev)
            q = attitude_update(q, w * h, prev[1])
            prev = (f * h, w * h)
        errors.append(np.linalg.norm(v - exact))
        assert errors[-1] < (wn * h) ** 2 / 6.0 * np.linalg.norm(f) * T
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)
    np.testing.assert_array_equal(velocity_increment_L(q0, f * H, w * H, f * H, w * H),
                                  velocity_increment_L(q0, f * H, w * H))


def test_sculling_motion_rectified_velocity():
    """theta_x = theta0 sin(Om t), f_B = (0, A sin(Om t), 0) over 10 periods: the velocity in L
    is (0, 0, A J1(theta0) T); the sculling compensation cuts the error 100-fold."""
    A, theta0, Om, T = 10.0, 0.05, 4.0 * math.pi, 5.0
    n = int(round(T / H))
    t = np.arange(n + 1) * H
    exact = np.array([0.0, 0.0, A * j1(theta0) * T])
    errors = {}
    for sculling in (False, True):
        v = np.zeros(3)
        prev = (None, None)
        for k in range(n):
            q = quat_from_axis_angle([1.0, 0.0, 0.0], theta0 * math.sin(Om * t[k]))
            dtheta = np.array([theta0 * (math.sin(Om * t[k + 1]) - math.sin(Om * t[k])), 0, 0])
            dv = np.array([0.0, A * (math.cos(Om * t[k]) - math.cos(Om * t[k + 1])) / Om, 0.0])
            v += velocity_increment_L(q, dv, dtheta, *prev)
            if sculling:
                prev = (dv, dtheta)
        errors[sculling] = np.linalg.norm(v - exact)
    assert errors[True] < 2e-5 * np.linalg.norm(exact)
    assert errors[False] > 100.0 * errors[True]


def test_one_sample_step_is_the_trapezoidal_rule():
    """navigation_step: X+ = X + (V + V+) dt / 2, V+ = V + C dv' + g(X_mid) dt."""
    p = np.array([100.0, 2000.0, -30.0])
    v = np.array([50.0, 300.0, 5.0])
    q = rotmat_to_quat(rotmat_from_pitch_yaw_roll(1.3, 0.01, 0.2))
    dv, dth = np.array([0.3, 0.01, -0.02]), np.array([1e-3, -2e-3, 5e-4])
    p1, v1, q1 = navigation_step(p, v, q, dv, dth, None, H, ONBOARD, t_s=12.0)
    dv_L = velocity_increment_L(q, dv, dth)
    g = ONBOARD.gravity_L(p + v * H / 2 + dv_L * H / 8, 12.0 + H / 2)
    np.testing.assert_allclose(v1, v + dv_L + g * H, rtol=1e-15, atol=1e-12)
    np.testing.assert_allclose(p1, p + (v + v1) * H / 2, rtol=1e-15, atol=1e-10)
    np.testing.assert_array_equal(q1, attitude_update(q, dth))


# --- navigation on analytic trajectories ----------------------------------------------------

R_ORBIT = A_M + 700e3
E1 = np.array([0.6, 0.8, 0.0])
E2 = np.array([-0.4, 0.3, math.sqrt(0.75)])


def _circular(t):
    n = math.sqrt(GM_M3_S2 / R_ORBIT**3)
    return (R_ORBIT * (math.cos(n * t) * E1 + math.sin(n * t) * E2),
            R_ORBIT * n * (-math.sin(n * t) * E1 + math.cos(n * t) * E2))


@pytest.mark.parametrize("n_zonal", [0, 2])
def test_coasting_orbit_300_s(n_zonal):
    """A body coasting in orbit (dv = 0) turning at a constant rate: 300 s at 100 Hz stay within
    1 m (it is ~3e-5 m) of the reference (central: the Kepler circle; J2: DOP853 with the same
    onboard gravity), the attitude within 1e-10 rad of the closed form."""
    onboard = OnboardModel(FRAME, n_zonal)
    p_I, v_I = _circular(0.0)
    p, v = FRAME.p_L_from_I(p_I), FRAME.v_L_from_I(v_I)
    y0 = np.concatenate([p, v])
    q0 = rotmat_to_quat(rotmat_from_pitch_yaw_roll(0.3, 0.1, -0.2))
    w_B = np.array([0.0, 0.0, -math.sqrt(GM_M3_S2 / R_ORBIT**3)]) + 0.01
    q, zero = q0, np.zeros(3)
    n = 30000
    for k in range(n):
        p, v, q = navigation_step(p, v, q, zero, w_B * H, (zero, w_B * H) if k else None, H,
                                  onboard, t_s=k * H)
    T = n * H
    if n_zonal == 0:
        p_I, v_I = _circular(T)
        p_ref, v_ref = FRAME.p_L_from_I(p_I), FRAME.v_L_from_I(v_I)
    else:
        sol = solve_ivp(lambda t, y: np.concatenate([y[3:], onboard.gravity_L(y[:3], t)]),
                        (0.0, T), y0, method="DOP853", rtol=1e-13, atol=1e-6)
        p_ref, v_ref = sol.y[:3, -1], sol.y[3:, -1]
    assert np.linalg.norm(p - p_ref) < 1e-3
    assert np.linalg.norm(v - v_ref) < 1e-5
    exact = quat_multiply(q0, quat_from_axis_angle(w_B, np.linalg.norm(w_B) * T))
    assert _angle_between(q, exact) < 1e-10


def test_paper_1_hz_step_on_the_orbit():
    """The navigation equations once a second (the paper's rate): 0.23 m after 300 s on the
    Kepler circle, 1e4 times the 100 Hz error (second order: (1 / 0.01)^2)."""
    onboard = OnboardModel(FRAME, 0)
    errors = []
    for dt in (1.0, 0.1):
        p_I, v_I = _circular(0.0)
        p, v, z = FRAME.p_L_from_I(p_I), FRAME.v_L_from_I(v_I), np.zeros(3)
        for k in range(int(round(300.0 / dt))):
            p, v, _ = translational_step(p, v, z, z, dt, onboard, t_s=k * dt)
        errors.append(np.linalg.norm(p - FRAME.p_L_from_I(_circular(300.0)[0])))
    assert 0.1 < errors[0] < 0.5
    assert errors[0] / errors[1] == pytest.approx(100.0, rel=0.01)


def _pad_body():
    """A body standing on the pad: R_LtB, and its error-free f_B (m/s^2), w_B (rad/s)."""
    R_LtB = rotmat_from_pitch_yaw_roll(math.pi / 2, 0.0, 0.4)
    f_Lt, w_Lt = ONBOARD.reference_vectors_Lt()
    return R_LtB, R_LtB.T @ f_Lt, R_LtB.T @ w_Lt


def test_navigating_on_the_pad_follows_the_rotating_earth():
    """60 s on the pad before lift-off with error-free increments: the solution at t = 0 is the
    pad (position 0, velocity w_IE x p_IL) within 1 mm and 1e-5 m/s, attitude R_LtB; the pad
    moved 28 km and its velocity turned by 2 m/s in L meanwhile."""
    R_LtB, f_B, w_B = _pad_body()
    t0 = -60.0
    p, v = ONBOARD.pad_state_L(t0)
    q = rotmat_to_quat(ONBOARD.R_L_Lt(t0) @ R_LtB)
    prev = None
    for k in range(6000):
        p, v, q = navigation_step(p, v, q, f_B * H, w_B * H, prev, H, ONBOARD, t_s=t0 + k * H)
        prev = (f_B * H, w_B * H)
    p_pad, v_pad = ONBOARD.pad_state_L(0.0)
    assert np.linalg.norm(p - p_pad) < 1e-3
    assert np.linalg.norm(v - v_pad) < 1e-5
    assert _angle_between(q, rotmat_to_quat(R_LtB)) < 1e-10
    assert np.linalg.norm(ONBOARD.pad_state_L(t0)[0]) > 2.5e4


# --- the system -----------------------------------------------------------------------------


def _increments(k):
    """A known, varying sample k (k >= 1): dv_B (m/s), dtheta_B (rad)."""
    return (np.array([0.3 + 0.01 * math.sin(0.3 * k), 0.098 * math.cos(0.05 * k), -0.02]),
            np.array([1e-3 * math.cos(0.2 * k), 2e-3 * math.sin(0.1 * k), 5e-4]))


class IncrementSource(LeafSystem):
    """Produces sample k's increments at T0 + k H, like the StrapdownImu (nothing at T0).

    ``unrestricted=True`` mimics the IMU's contract; False is a discrete producer.
    """

    def __init__(self, unrestricted=True):
        super().__init__()
        self._meas = self.DeclareDiscreteState(6)
        self._k = self.DeclareDiscreteState(np.array([0.0, T0]))  # sample count, its time
        self.DeclareStateOutputPort("measurement", self._meas)
        if unrestricted:
            self.DeclarePeriodicUnrestrictedUpdateEvent(H, T0, self._unrestricted)
        else:
            self.DeclarePeriodicDiscreteUpdateEvent(H, T0, self._discrete)

    def _next(self, context):
        k, t_last = context.get_discrete_state(self._k).get_value()
        t = context.get_time()
        if t <= t_last:
            return None
        dv, dth = _increments(int(k) + 1)
        return np.concatenate([dv, dth]), np.array([k + 1.0, t])

    def _unrestricted(self, context, state):
        out = self._next(context)
        if out is not None:
            state.get_mutable_discrete_state(self._meas).SetFromVector(out[0])
            state.get_mutable_discrete_state(self._k).SetFromVector(out[1])

    def _discrete(self, context, discrete_state):
        out = self._next(context)
        if out is not None:
            discrete_state.get_mutable_vector(self._meas).SetFromVector(out[0])
            discrete_state.get_mutable_vector(self._k).SetFromVector(out[1])


def _initial():
    R_LtB, _, _ = _pad_body()
    p0, v0 = ONBOARD.pad_state_L(T0)
    return p0, v0, rotmat_to_quat(ONBOARD.R_L_Lt(T0) @ R_LtB)


def _diagram(source, nav):
    builder = DiagramBuilder()
    builder.AddNamedSystem("source", source)
    builder.AddNamedSystem("StrapdownNavigator", nav)
    builder.Connect(source.GetOutputPort("measurement"), nav.GetInputPort("imu_measurement"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_context().SetTime(T0)
    simulator.Initialize()
    return diagram, simulator


def _plain_reference(n, sequence, nav_every=1):
    """The navigator's algorithm written with the public functions: (t, p, v, q) after n
    samples of ``sequence(k)`` at T0 + k H."""
    p, v, q = _initial()
    times = [T0 + k * H for k in range(n + 1)]
    prev = (None, None)
    p_c, v_c, t_c = p, v, T0
    W, S = np.zeros(3), np.zeros(3)
    g = ONBOARD.gravity_L(p, T0)
    for k in range(1, n + 1):
        dv, dth = sequence(k)
        h = times[k] - times[k - 1]
        dv_L = velocity_increment_L(q, dv, dth, *prev)
        q = attitude_update(q, dth, prev[1])
        S = S + (W + 0.5 * dv_L) * h
        W = W + dv_L
        prev = (dv, dth)
        if k % nav_every == 0:
            p_c, v_c, g = translational_step(p_c, v_c, W, S, times[k] - t_c, ONBOARD, t_s=t_c)
            p, v, t_c, W, S = p_c, v_c, times[k], np.zeros(3), np.zeros(3)
        else:
            tau = times[k] - t_c
            p = p_c + v_c * tau + S + 0.5 * g * tau**2
            v = v_c + W + g * tau
    return times[n], p, v, q


def test_ports_and_structure():
    p0, v0, q0 = _initial()
    nav = StrapdownNavigator(ONBOARD, p0, v0, q0, T0)
    assert nav.num_input_ports() == 1 and nav.num_output_ports() == 1
    u = nav.GetInputPort("imu_measurement")
    assert u.size() == msg.IMU_INCREMENTS.size == 6
    y = nav.GetOutputPort("nav_solution")
    context = nav.CreateDefaultContext()
    assert isinstance(y.Allocate(), AbstractValue)
    assert not nav.HasAnyDirectFeedthrough()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == NAVIGATOR_STATE.size
    sol = y.Eval(context)
    assert isinstance(sol, msg.NavSolution)
    assert sol.source == "sins" and sol.valid and sol.t_s == T0
    np.testing.assert_array_equal(sol.p_L, p0)
    np.testing.assert_array_equal(sol.v_L, v0)
    assert nav.samples_per_cycle == 1
    assert StrapdownNavigator(ONBOARD, p0, v0, q0, T0, navigation_period_s=1.0).samples_per_cycle \
        == 100
    with pytest.raises(ValueError):
        StrapdownNavigator(ONBOARD, p0, v0, q0, T0, navigation_period_s=0.015)


def test_on_pad_constructor():
    R_LtB, _, w_B = _pad_body()
    q0 = rotmat_to_quat(ONBOARD.R_L_Lt(T0) @ R_LtB)
    nav = StrapdownNavigator.on_pad(ONBOARD, q0, T0)
    sol = nav.GetOutputPort("nav_solution").Eval(nav.CreateDefaultContext())
    p0, v0 = ONBOARD.pad_state_L(T0)
    np.testing.assert_allclose(sol.p_L, p0, atol=1e-9)
    np.testing.assert_allclose(sol.v_L, v0, atol=1e-12)
    np.testing.assert_allclose(sol.w_IB_B, w_B, atol=1e-15)
    assert np.linalg.norm(sol.w_IB_B) == pytest.approx(OMEGA_E_RAD_S, rel=1e-12)


@pytest.mark.parametrize("nav_period_s", [H, 1.0])
def test_each_sample_consumed_once_and_matches_the_plain_functions(nav_period_s):
    """250 samples from an unrestricted producer at the navigator's own instants: the
    navigator consumes each once (the zero-length sample at the start is skipped) and its
    solution equals the plain functions' (100 Hz, and the paper's 1 Hz with its between-cycle
    propagation, 50 samples into the third cycle)."""
    p0, v0, q0 = _initial()
    nav = StrapdownNavigator(ONBOARD, p0, v0, q0, T0, period_s=H,
                             navigation_period_s=nav_period_s)
    n = 250
    diagram, simulator = _diagram(IncrementSource(), nav)
    simulator.AdvanceTo(T0 + (n + 0.5) * H)
    context = nav.GetMyContextFromRoot(simulator.get_context())
    assert nav.samples_consumed(context) == n
    sol = nav.GetOutputPort("nav_solution").Eval(context)
    t, p, v, q = _plain_reference(n, _increments, nav_every=nav.samples_per_cycle)
    assert sol.t_s == pytest.approx(t, abs=1e-12)
    np.testing.assert_allclose(sol.p_L, p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol.v_L, v, rtol=0, atol=1e-11)
    assert _angle_between(sol.q_LB, q) < 1e-14
    np.testing.assert_allclose(sol.w_IB_B, _increments(n)[1] / H, rtol=1e-9)
    x = nav.state_vector(context)
    assert x[NAVIGATOR_STATE.index("n_cycle")] == n % nav.samples_per_cycle


def test_a_discrete_producer_is_read_one_sample_late():
    """The contract's reason (DESIGN section 10): with a discrete producer at the same instants
    the navigator reads the previous sample (zeros first), so its solution is the plain
    functions' on the sequence shifted by one."""
    p0, v0, q0 = _initial()
    nav = StrapdownNavigator(ONBOARD, p0, v0, q0, T0)
    n = 50
    diagram, simulator = _diagram(IncrementSource(unrestricted=False), nav)
    simulator.AdvanceTo(T0 + (n + 0.5) * H)
    sol = nav.GetOutputPort("nav_solution").Eval(nav.GetMyContextFromRoot(simulator.get_context()))

    def late(k):
        return (np.zeros(3), np.zeros(3)) if k == 1 else _increments(k - 1)

    _, p, v, q = _plain_reference(n, late)
    np.testing.assert_allclose(sol.v_L, v, rtol=0, atol=1e-11)
    _, p_fresh, v_fresh, _ = _plain_reference(n, _increments)
    assert np.linalg.norm(sol.v_L - v_fresh) > 1e-3


class PadIntegrals(LeafSystem):
    """The plant's sensed_integrals of the body at rest on the pad: f_B t and w_B t."""

    def __init__(self, f_B, w_B):
        super().__init__()
        self.DeclareVectorOutputPort(
            "sensed_integrals", BasicVector(msg.SENSED_INTEGRALS.size),
            lambda context, out: out.SetFromVector(np.concatenate(
                [f_B * context.get_time(), w_B * context.get_time(), np.zeros(3)])))


def test_with_the_strapdown_imu_on_the_pad():
    """The real StrapdownImu (errors off, same period and offset) feeding the navigator on the
    pad for 2 s: every sample consumed, the solution the pad's (1e-6 m, 1e-8 m/s)."""
    R_LtB, f_B, w_B = _pad_body()
    imu = StrapdownImu(AccelerometerGrade.errors_off(), GyroGrade.errors_off(), H,
                       np.random.default_rng(0), offset_s=T0)
    p0, v0, q0 = _initial()
    nav = StrapdownNavigator.on_pad(ONBOARD, q0, T0, period_s=H, offset_s=T0)
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("pad", PadIntegrals(f_B, w_B))
    builder.AddNamedSystem("StrapdownImu", imu)
    builder.AddNamedSystem("StrapdownNavigator", nav)
    builder.Connect(source.get_output_port(), imu.GetInputPort("sensed_integrals"))
    builder.Connect(imu.GetOutputPort("measurement"), nav.GetInputPort("imu_measurement"))
    simulator = Simulator(builder.Build())
    simulator.get_mutable_context().SetTime(T0)
    simulator.Initialize()
    n = 200
    simulator.AdvanceTo(T0 + (n + 0.5) * H)
    context = nav.GetMyContextFromRoot(simulator.get_context())
    assert nav.samples_consumed(context) == n
    sol = nav.GetOutputPort("nav_solution").Eval(context)
    p_pad, v_pad = ONBOARD.pad_state_L(sol.t_s)
    assert sol.t_s == pytest.approx(T0 + n * H, abs=1e-12)
    assert np.linalg.norm(sol.p_L - p_pad) < 1e-6
    assert np.linalg.norm(sol.v_L - v_pad) < 1e-8
    assert _angle_between(sol.q_LB, rotmat_to_quat(ONBOARD.R_L_Lt(sol.t_s) @ R_LtB)) < 1e-12
