"""The GSP navigation algorithm: the preprocessor's drift model, the gimbal-angle attitude, the
navigation block on a coasting orbit, and the PlatformNavigator system (ports, no feedthrough,
the timing contract, the drift compensation and what it cannot compensate) with the
GyroStabilizedPlatform in a small diagram.

References (each test names its own): the platform model's drift rate
(lvnav.sensors.platform.drift_rate) with the expected coefficients; the quaternion of
rotmat_from_pitch_yaw_roll; a J2 orbit integrated by DOP853 at rtol 1e-13 with the truth's
gravity formula (lvnav.earth.gravitation) at the onboard model's degree; a known motion
(constant specific force in I, constant body rate) in closed form: the attitude
q_LB = q_LI q_IB(t), the body rate w_B, and the navigation equations over each cycle with the
exact increments dW = f_L T, dS = f_L T^2 / 2; DESIGN section 10 for the update order.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from scipy.integrate import solve_ivp

from lvnav import messages as msg
from lvnav.earth import GM_M3_S2, OMEGA_E_RAD_S, gravitation
from lvnav.frames import (
    LaunchFrame,
    pitch_yaw_roll_from_rotmat,
    quat_conjugate,
    quat_from_rotation_vector,
    quat_multiply,
    quat_to_rotmat,
    rotation_vector_from_quat,
    rotmat_from_pitch_yaw_roll,
    rotmat_to_quat,
)
from lvnav.models.grades import PlatformGrade
from lvnav.navigation.onboard_model import OnboardModel
from lvnav.navigation.platform import (
    NAVIGATOR_STATE,
    PlatformNavigator,
    expected_drift_increment,
    platform_attitude_estimate,
    quat_from_gimbal_angles,
)
from lvnav.navigation.strapdown import translational_step
from lvnav.sensors.platform import GyroStabilizedPlatform, drift_rate, drift_rotation

H = 0.02  # s: the platform's 50 Hz
T0 = -0.5  # s: a start before lift-off
KOUROU = (math.radians(5.236), math.radians(-52.775), 0.0, math.radians(20.0), 1.3)
FRAME = LaunchFrame.from_site(*KOUROU)
ONBOARD = OnboardModel(FRAME)
R_LI = FRAME.R_IL.T
Q_LI = rotmat_to_quat(R_LI)


def _angle_between(q_a, q_b):
    return float(np.linalg.norm(rotation_vector_from_quat(quat_multiply(quat_conjugate(q_a),
                                                                         q_b))))


# -- plain functions -------------------------------------------------------------------------


def test_expected_drift_increment_is_the_platform_model_with_expected_coefficients():
    """Reference: dOmega = drift_rate(dW_P / dt, expected coefficients) dt, the sensor model's
    formula; the drawn (random) parts of the grade play no role."""
    grade = PlatformGrade(free_drift_expected_deg_h=[0.3, -0.2, 0.25],
                          acceleration_drift_expected_deg_h_per_g=[0.2, 0.5, -0.3],
                          unbalance_drift_expected_deg_h_per_g=[0.1, -0.4, 0.6],
                          rigidity_drift_expected_deg_h_per_g2=[0.05, 0.02, -0.07])
    dW_P = np.array([0.8, -1.5, 0.4])
    expected = drift_rate(dW_P / H, grade.free_drift_expected_si,
                          grade.acceleration_drift_expected_si, grade.unbalance_drift_expected_si,
                          grade.rigidity_drift_expected_si) * H
    np.testing.assert_allclose(expected_drift_increment(dW_P, H, grade), expected, rtol=1e-14)
    no_random = dataclasses.replace(grade, free_drift_sigma_deg_h=0.0,
                                    acceleration_drift_sigma_deg_h_per_g=0.0)
    np.testing.assert_array_equal(expected_drift_increment(dW_P, H, grade),
                                  expected_drift_increment(dW_P, H, no_random))


def test_gimbal_quaternion_and_the_platform_attitude_estimate():
    """Reference: q_PB of the gimbal angles is the quaternion of rotmat_from_pitch_yaw_roll;
    Lambda = q(eps_hat) is the inverse of the platform's exact drift rotation."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        angles = rng.uniform([-math.pi, -1.5, -math.pi], [math.pi, 1.5, math.pi])
        q = quat_from_gimbal_angles(*angles)
        assert _angle_between(q, rotmat_to_quat(rotmat_from_pitch_yaw_roll(*angles))) < 1e-15
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
    eps = np.array([2e-3, -1e-3, 4e-3])
    np.testing.assert_allclose(quat_to_rotmat(platform_attitude_estimate(eps)),
                               drift_rotation(eps).T, atol=1e-16)


# -- the navigation block on a coasting orbit ------------------------------------------------

R_ORBIT = 6378137.0 + 400e3
E1 = np.array([0.6, 0.8, 0.0])
E2 = np.array([-0.4, 0.3, math.sqrt(0.75)])
N_ORBIT = math.sqrt(GM_M3_S2 / R_ORBIT**3)
W_ORBIT_B = np.array([0.01, -0.02, -N_ORBIT])  # rad/s: a slow constant body rate
Q0_ORBIT_LB = rotmat_to_quat(rotmat_from_pitch_yaw_roll(0.3, 0.1, -0.2))


def _q_LB_orbit(tau):
    return quat_multiply(Q0_ORBIT_LB, quat_from_rotation_vector(W_ORBIT_B * tau))


@pytest.mark.parametrize("nav_period_s, p_bound, v_bound", [(1.0, 0.8, 2e-3), (H, 3e-4, 1e-6)])
def test_coasting_orbit_300_s(nav_period_s, p_bound, v_bound):
    """An error-free platform on a coasting 400 km orbit (dW = 0, the body turning at a
    constant rate) for 300 s at 50 Hz, against the orbit integrated by DOP853 with the truth's
    J2 gravity formula: the paper's 1 Hz navigation step is 0.27 m and 7.1e-4 m/s off (second
    order in the step), the step at every sample 1.1e-4 m and 2.8e-7 m/s (bounds about 3x);
    the attitude from the gimbal angles is exact (measured 1e-17 rad, bound 1e-15) and so is the
    body rate (2e-14 rad/s, bound 1e-13)."""
    p_I, v_I = R_ORBIT * E1, R_ORBIT * N_ORBIT * E2
    p0, v0 = FRAME.p_L_from_I(p_I), FRAME.v_L_from_I(v_I)
    nav = PlatformNavigator(ONBOARD, PlatformGrade.errors_off(), p0, v0, 0.0, period_s=H,
                            navigation_period_s=nav_period_s, q0_LB=Q0_ORBIT_LB)
    x = nav.initial_state()
    n = 15000
    for k in range(1, n + 1):
        angles = pitch_yaw_roll_from_rotmat(quat_to_rotmat(_q_LB_orbit(k * H)))
        x = nav.advance(x, k * H, [0.0, 0.0, 0.0, *angles])
    T = n * H
    sol = solve_ivp(lambda t, y: np.concatenate([y[3:], gravitation(y[:3], ONBOARD.n_zonal)]),
                    (0.0, T), np.concatenate([p_I, v_I]), method="DOP853", rtol=1e-13, atol=1e-6)
    p_ref, v_ref = FRAME.p_L_from_I(sol.y[:3, -1]), FRAME.v_L_from_I(sol.y[3:, -1])
    dp = np.linalg.norm(x[NAVIGATOR_STATE.p_L] - p_ref)
    dv = np.linalg.norm(x[NAVIGATOR_STATE.v_L] - v_ref)
    assert dp < p_bound and dv < v_bound
    assert _angle_between(x[NAVIGATOR_STATE.q_LB], _q_LB_orbit(T)) < 1e-15
    np.testing.assert_allclose(x[NAVIGATOR_STATE.w_IB_B], W_ORBIT_B, rtol=0, atol=1e-13)
    assert x[NAVIGATOR_STATE.index("samples")] == n


# -- the system ------------------------------------------------------------------------------

F_I = np.array([12.0, -25.0, 31.0])  # m/s^2: a constant specific force in I (4.3 g)
F_L = R_LI @ F_I
W_B = np.array([0.05, -0.2, 0.1])  # rad/s: a constant body rate
Q0_IB = rotmat_to_quat(FRAME.R_IL @ rotmat_from_pitch_yaw_roll(1.3, 0.1, -0.2))
P0_L, V0_L = ONBOARD.pad_state_L(T0)


def _q_IB(t):
    return quat_multiply(Q0_IB, quat_from_rotation_vector(W_B * (t - T0)))


def _q_LB(t):
    return quat_multiply(Q_LI, _q_IB(t))


class Motion(LeafSystem):
    """sensed_integrals and truth_state of the known motion: constant f_I, constant w_B.

    With ``feedback=True`` it also has an abstract input ``nav_solution`` (unused), on which its
    outputs depend (a Python output port is direct-feedthrough by default): a closed loop
    through the platform and the navigator then builds only if neither has feedthrough.
    """

    def __init__(self, feedback=False):
        super().__init__()
        if feedback:
            self.DeclareAbstractInputPort("nav_solution", AbstractValue.Make(msg.NAV_INVALID))
        self.DeclareVectorOutputPort("sensed_integrals", BasicVector(msg.SENSED_INTEGRALS.size),
                                     self._integrals)
        self.DeclareVectorOutputPort("truth_state", BasicVector(msg.TRUTH_STATE.size),
                                     self._truth)

    def _integrals(self, context, out):
        u = np.zeros(msg.SENSED_INTEGRALS.size)
        u[msg.SENSED_INTEGRALS.W_I] = 7.0 + F_I * (context.get_time() - T0)
        out.SetFromVector(u)

    def _truth(self, context, out):
        x = np.zeros(msg.TRUTH_STATE.size)
        x[msg.TRUTH_STATE.q_IB] = _q_IB(context.get_time())
        x[msg.TRUTH_STATE.w_IB_B] = W_B
        out.SetFromVector(x)


def _navigator(grade, **kwargs):
    kwargs.setdefault("q0_LB", _q_LB(T0))
    return PlatformNavigator(ONBOARD, grade, P0_L, V0_L, T0, period_s=H, offset_s=T0, **kwargs)


def _diagram(platform, nav, feedback=False):
    builder = DiagramBuilder()
    motion = builder.AddNamedSystem("motion", Motion(feedback))
    builder.AddNamedSystem("GyroStabilizedPlatform", platform)
    builder.AddNamedSystem("PlatformNavigator", nav)
    builder.Connect(motion.GetOutputPort("sensed_integrals"),
                    platform.GetInputPort("sensed_integrals"))
    builder.Connect(motion.GetOutputPort("truth_state"), platform.GetInputPort("truth_state"))
    builder.Connect(platform.GetOutputPort("measurement"),
                    nav.GetInputPort("platform_measurement"))
    if feedback:
        builder.Connect(nav.GetOutputPort("nav_solution"), motion.GetInputPort("nav_solution"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_context().SetTime(T0)
    simulator.Initialize()
    return diagram, simulator


def _platform(grade, seed=0):
    return GyroStabilizedPlatform(grade, FRAME, H, np.random.default_rng(seed), offset_s=T0)


def _run(platform, nav, n):
    """The navigator's solution and the platform's context after n samples."""
    _, simulator = _diagram(platform, nav)
    simulator.AdvanceTo(T0 + (n + 0.5) * H)
    root = simulator.get_context()
    nav_context = nav.GetMyContextFromRoot(root)
    assert nav.samples_consumed(nav_context) == n
    return (nav.GetOutputPort("nav_solution").Eval(nav_context),
            platform.GetMyContextFromRoot(root))


def _reference_pv(n, samples_per_cycle, f_L=F_L):
    """The navigation equations on the exact increments of the known motion, after n samples:
    cycles of T = N H with dW = f_L T, dS = f_L T^2 / 2, then the carried-forward solution."""
    T = samples_per_cycle * H
    p, v, t_c = P0_L, V0_L, T0
    g = ONBOARD.gravity_L(P0_L, T0)
    for _ in range(n // samples_per_cycle):
        p, v, g = translational_step(p, v, f_L * T, 0.5 * f_L * T * T, T, ONBOARD, t_s=t_c)
        t_c += T
    tau = (n % samples_per_cycle) * H
    return p + v * tau + 0.5 * (f_L + g) * tau * tau, v + (f_L + g) * tau


def test_ports_no_feedthrough_and_a_loop_builds():
    nav = _navigator(PlatformGrade())
    assert nav.num_input_ports() == 1 and nav.num_output_ports() == 1
    assert nav.GetInputPort("platform_measurement").size() == msg.PLATFORM_MEASUREMENT.size
    assert isinstance(nav.GetOutputPort("nav_solution").Allocate(), AbstractValue)
    assert not nav.HasAnyDirectFeedthrough()
    context = nav.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == NAVIGATOR_STATE.size
    sol = nav.GetOutputPort("nav_solution").Eval(context)
    assert isinstance(sol, msg.NavSolution)
    assert sol.source == "gsp" and sol.valid and sol.t_s == T0
    np.testing.assert_array_equal(sol.p_L, P0_L)
    assert _angle_between(sol.q_LB, _q_LB(T0)) < 1e-15
    assert nav.samples_per_cycle == 50
    assert _navigator(PlatformGrade(), navigation_period_s=H).samples_per_cycle == 1
    with pytest.raises(ValueError):
        _navigator(PlatformGrade(), navigation_period_s=0.03)
    # the closed loop motion -> platform -> navigator -> motion builds and runs
    platform = _platform(PlatformGrade())
    diagram, simulator = _diagram(platform, nav, feedback=True)
    simulator.AdvanceTo(T0 + 3.5 * H)
    assert nav.samples_consumed(nav.GetMyContextFromRoot(simulator.get_context())) == 3


def test_on_pad_constructor():
    q0 = _q_LB(T0)
    nav = PlatformNavigator.on_pad(ONBOARD, PlatformGrade(), T0, q0_LB=q0)
    sol = nav.GetOutputPort("nav_solution").Eval(nav.CreateDefaultContext())
    p0, v0 = ONBOARD.pad_state_L(T0)
    np.testing.assert_allclose(sol.p_L, p0, atol=1e-9)
    np.testing.assert_allclose(sol.v_L, v0, atol=1e-12)
    assert np.linalg.norm(sol.w_IB_B) == pytest.approx(OMEGA_E_RAD_S, rel=1e-12)
    np.testing.assert_allclose(quat_to_rotmat(sol.q_LB) @ sol.w_IB_B,
                               FRAME.v_L_from_I([0.0, 0.0, OMEGA_E_RAD_S]), atol=1e-18)
    unknown = PlatformNavigator.on_pad(ONBOARD, PlatformGrade(), T0)
    sol = unknown.GetOutputPort("nav_solution").Eval(unknown.CreateDefaultContext())
    np.testing.assert_array_equal(sol.q_LB, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(sol.w_IB_B, np.zeros(3))


@pytest.mark.parametrize("nav_period_s", [1.0, H])
def test_error_free_platform_in_the_loop_matches_the_closed_form(nav_period_s):
    """The platform (errors off) and the navigator at the same instants, 130 samples (2.6 s:
    into the third 1 Hz cycle): each sample consumed once, p, v equal the navigation equations
    on the exact increments to rounding (measured 3e-13 m and 5e-13 m/s, bounds 1e-12 and
    2e-12), the attitude q_LI q_IB(t) (1e-15 rad) and the body rate w_B (5e-14 rad/s)."""
    nav = _navigator(PlatformGrade.errors_off(), navigation_period_s=nav_period_s)
    n = 130
    sol, _ = _run(_platform(PlatformGrade.errors_off()), nav, n)
    t = T0 + n * H
    assert sol.t_s == pytest.approx(t, abs=1e-12)
    p, v = _reference_pv(n, nav.samples_per_cycle)
    np.testing.assert_allclose(sol.p_L, p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.v_L, v, rtol=0, atol=2e-12)
    assert _angle_between(sol.q_LB, _q_LB(t)) < 1e-15
    np.testing.assert_allclose(sol.w_IB_B, W_B, rtol=0, atol=5e-14)


DRIFT = dict(free_drift_expected_deg_h=[3600.0, -7200.0, 1800.0],
             acceleration_drift_expected_deg_h_per_g=[500.0, 800.0, -600.0],
             unbalance_drift_expected_deg_h_per_g=[400.0, -300.0, 700.0],
             rigidity_drift_expected_deg_h_per_g2=[50.0, -80.0, 60.0])
"""Drift coefficients inflated (deg/s instead of deg/h) so that 2 s turn the platform by a
few degrees: the compensation then has something to do."""


def test_expected_drift_is_compensated_exactly():
    """Drift on with zero sigmas (the actual drift is the expected one), every other error off:
    the platform turns by 6.5 deg in 2.6 s, and the navigator's solution is the error-free
    closed form all the same, to rounding (1e-12 m, 2e-12 m/s, 1e-15 rad); its eps_hat is the
    platform's eps. The same run navigated without the compensation is off by the platform's
    turn."""
    grade = PlatformGrade.only(**DRIFT)
    n = 130
    platform = _platform(grade)
    sol, platform_context = _run(platform, _navigator(grade), n)
    eps = platform.drift_angle(platform_context)
    assert np.linalg.norm(eps) > 0.1
    t = T0 + n * H
    p, v = _reference_pv(n, 50)
    np.testing.assert_allclose(sol.p_L, p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.v_L, v, rtol=0, atol=2e-12)
    assert _angle_between(sol.q_LB, _q_LB(t)) < 1e-15

    nav = _navigator(grade)
    _, simulator = _diagram(_platform(grade), nav)
    simulator.AdvanceTo(t + 0.5 * H)
    x = nav.state_vector(nav.GetMyContextFromRoot(simulator.get_context()))
    np.testing.assert_allclose(x[NAVIGATOR_STATE.eps_hat], eps, rtol=1e-12)

    blind, _ = _run(_platform(grade), _navigator(PlatformGrade.errors_off()), n)
    assert _angle_between(blind.q_LB, _q_LB(t)) == pytest.approx(np.linalg.norm(eps), rel=1e-9)
    assert np.linalg.norm(blind.v_L - v) > 1.0


def test_random_drift_and_alignment_are_not_compensated():
    """Reference: the navigator knows neither R_HB nor the random drift. With the azimuth
    alignment error alone, its increments are R_HB dW_L: its solution is the closed form with
    f_L replaced by R_HB f_L, its velocity off by (R_HB - I) f_L t (to the gravity gradient's
    share, 1e-6 of it here), its attitude by the turn dA; with the random free drift alone its
    attitude is off by exactly the platform's eps."""
    n = 100
    t = n * H
    grade = PlatformGrade.only(alignment_azimuth_sigma_arcsec=3600.0)
    platform = _platform(grade, seed=3)
    sol, _ = _run(platform, _navigator(grade), n)
    R_HB = platform.errors.R_HB
    p, v = _reference_pv(n, 50, R_HB @ F_L)
    np.testing.assert_allclose(sol.p_L, p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sol.v_L, v, rtol=0, atol=2e-12)
    np.testing.assert_allclose(sol.v_L - _reference_pv(n, 50)[1], (R_HB - np.eye(3)) @ F_L * t,
                               rtol=0, atol=1e-5)
    dA = platform.errors.alignment_rad[0]
    assert abs(dA) > 1e-4
    assert _angle_between(sol.q_LB, _q_LB(T0 + t)) == pytest.approx(abs(dA), rel=1e-9)

    grade = PlatformGrade.only(free_drift_sigma_deg_h=3600.0)
    platform = _platform(grade, seed=4)
    sol, platform_context = _run(platform, _navigator(grade), n)
    eps = platform.drift_angle(platform_context)
    np.testing.assert_allclose(eps, platform.errors.free_drift * t, rtol=1e-12)
    assert _angle_between(sol.q_LB, _q_LB(T0 + t)) == pytest.approx(np.linalg.norm(eps),
                                                                     rel=1e-9)


class Samples(LeafSystem):
    """An unrestricted producer of known platform samples at T0 + k H (nothing at T0)."""

    def __init__(self):
        super().__init__()
        self._meas = self.DeclareDiscreteState(6)
        self._k = self.DeclareDiscreteState(np.array([0.0, T0]))
        self.DeclareStateOutputPort("measurement", self._meas)
        self.DeclarePeriodicUnrestrictedUpdateEvent(H, T0, self._update)

    def _update(self, context, state):
        k, t_last = context.get_discrete_state(self._k).get_value()
        t = context.get_time()
        if t > t_last:
            state.get_mutable_discrete_state(self._meas).SetFromVector(_sample(int(k) + 1))
            state.get_mutable_discrete_state(self._k).SetFromVector([k + 1.0, t])


def _sample(k):
    return np.array([0.3 + 0.01 * math.sin(0.3 * k), 0.2 * math.cos(0.05 * k), -0.02,
                     1.0 + 0.01 * k, 0.05 * math.sin(0.1 * k), -0.3 + 0.002 * k])


def test_each_sample_consumed_once_and_equal_to_advance():
    """120 samples of a known sequence from an unrestricted producer at the navigator's own
    instants: each consumed once (the zero-length sample at the start skipped), the state equal
    to :meth:`PlatformNavigator.advance` over the sequence, 20 samples into the third cycle;
    without an initial attitude the first sample's body rate is zero."""
    grade = PlatformGrade.only(**DRIFT)
    nav = _navigator(grade, q0_LB=None)
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("samples", Samples())
    builder.AddNamedSystem("PlatformNavigator", nav)
    builder.Connect(source.GetOutputPort("measurement"), nav.GetInputPort("platform_measurement"))
    simulator = Simulator(builder.Build())
    simulator.get_mutable_context().SetTime(T0)
    simulator.Initialize()
    context = nav.GetMyContextFromRoot(simulator.get_context())
    simulator.AdvanceTo(T0 + 1.5 * H)
    np.testing.assert_array_equal(nav.state_vector(context)[NAVIGATOR_STATE.w_IB_B], np.zeros(3))
    n = 120
    simulator.AdvanceTo(T0 + (n + 0.5) * H)
    assert nav.samples_consumed(context) == n
    x = nav.initial_state()
    for k in range(1, n + 1):
        x = nav.advance(x, T0 + k * H, _sample(k))
    np.testing.assert_allclose(nav.state_vector(context), x, rtol=1e-13, atol=1e-12)
    assert x[NAVIGATOR_STATE.index("n_cycle")] == 20
    assert np.linalg.norm(x[NAVIGATOR_STATE.sum_dOmega]) > 0.0
    with pytest.raises(ValueError):
        nav.advance(x, x[NAVIGATOR_STATE.index("t")], _sample(1))
