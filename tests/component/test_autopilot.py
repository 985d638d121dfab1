"""The attitude autopilot: the attitude error, the PD law, and the Autopilot system's TVC and
RACS commands against hand computations on the nominal vehicle schedules."""

import math

import numpy as np
import pytest

from lvnav import messages as msg
from lvnav.builder import launch_frame
from lvnav.control.autopilot import (
    Autopilot,
    AutopilotConfig,
    attitude_error,
    desired_acceleration,
)
from lvnav.control.vehicle_model import NominalVehicle
from lvnav.earth import OMEGA_E_RAD_S
from lvnav.frames import (
    geodetic_from_xyz,
    quat_conjugate,
    quat_from_axis_angle,
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalize,
)
from lvnav.models.standard_atmosphere import default_table

DEG = math.radians(1.0)
Q_CMD = quat_normalize(np.array([0.9, 0.1, -0.3, 0.3]))  # an arbitrary commanded attitude


# -- attitude_error --------------------------------------------------------------------------


def test_error_is_zero_for_equal_attitudes():
    np.testing.assert_array_equal(attitude_error(Q_CMD, Q_CMD), np.zeros(3))


def test_small_rotation_about_body_z_gives_its_angle_on_z():
    """q_LB = q_cmd (x) rot(Z_B, a): the rotation from the commanded axes to the actual ones is
    +a about Z, expressed in B (definition)."""
    a = 0.5 * DEG
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 0, 1], a))
    np.testing.assert_allclose(attitude_error(Q_CMD, q), [0.0, 0.0, a], atol=1e-15)


@pytest.mark.parametrize("phi", [[0.01, -0.02, 0.03], [0.5, 0.2, -1.0], [-2.0, 1.0, 0.5]])
def test_error_is_the_body_rotation_vector_from_command_to_actual(phi):
    """q_LB = q_cmd (x) exp(phi) with |phi| < pi gives exactly phi (rotation vector in B)."""
    q = quat_multiply(Q_CMD, quat_from_rotation_vector(np.array(phi)))
    np.testing.assert_allclose(attitude_error(Q_CMD, q), phi, atol=1e-12)


def test_large_error_keeps_its_magnitude_and_takes_the_short_way():
    """170 deg about an axis gives 170 deg; 190 deg gives 170 deg about the opposite axis."""
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    q170 = quat_multiply(Q_CMD, quat_from_axis_angle(axis, math.radians(170.0)))
    err = attitude_error(Q_CMD, q170)
    assert np.linalg.norm(err) == pytest.approx(math.radians(170.0), rel=1e-12)
    np.testing.assert_allclose(err / np.linalg.norm(err), axis, atol=1e-12)
    q190 = quat_multiply(Q_CMD, quat_from_axis_angle(axis, math.radians(190.0)))
    np.testing.assert_allclose(attitude_error(Q_CMD, q190), -math.radians(170.0) * axis,
                               atol=1e-12)


def test_q_and_minus_q_give_the_same_error():
    q = quat_multiply(Q_CMD, quat_from_rotation_vector(np.array([0.3, -0.1, 0.2])))
    ref = attitude_error(Q_CMD, q)
    np.testing.assert_allclose(attitude_error(Q_CMD, -q), ref, atol=1e-15)
    np.testing.assert_allclose(attitude_error(-Q_CMD, q), ref, atol=1e-15)


# -- desired_acceleration --------------------------------------------------------------------


def test_pd_law_is_the_second_order_closed_form():
    """alpha = -(wn^2 + k) theta - 2 zeta wn w (closed form of the PD loop)."""
    theta = np.array([0.01, -0.02, 0.005])
    w = np.array([-0.003, 0.001, 0.002])
    wn, zeta = 2.0, 0.7
    np.testing.assert_allclose(desired_acceleration(theta, w, wn, zeta),
                               -wn**2 * theta - 2 * zeta * wn * w, rtol=1e-14)
    np.testing.assert_allclose(desired_acceleration(theta, w, wn, zeta, stiffness_extra=1.5),
                               -(wn**2 + 1.5) * theta - 2 * zeta * wn * w, rtol=1e-14)


def test_max_rate_caps_the_implied_rate_command():
    """At rest, alpha = kd w_des with |w_des| capped at max_rate: |alpha| = 2 zeta wn max_rate
    along -theta (hand computation); below the cap the law is unchanged."""
    wn, zeta, cap = 0.6, 0.8, math.radians(3.0)
    theta = np.array([0.0, 0.3, -0.4])  # 0.5 rad: w_des 0.1875 rad/s uncapped
    alpha = desired_acceleration(theta, np.zeros(3), wn, zeta, max_rate=cap)
    np.testing.assert_allclose(alpha, -2 * zeta * wn * cap * theta / 0.5, rtol=1e-14)
    small = 1e-3 * theta
    np.testing.assert_allclose(desired_acceleration(small, np.zeros(3), wn, zeta, max_rate=cap),
                               -wn**2 * small, rtol=1e-14)


# -- the Autopilot system ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def setup(vv01):
    frame, _ = launch_frame(vv01.launch)
    vehicle = NominalVehicle.from_vehicle(vv01.vehicle)
    gains: AutopilotConfig = vv01.autopilot
    autopilot = Autopilot(gains, vehicle, frame, 0.02, 0.0)
    return autopilot, vehicle, frame, gains


def _outputs(setup, t, q_LB, p_I, v_I, w_B=(0.0, 0.0, 0.0), q_cmd=Q_CMD, valid=True):
    """One autopilot sample at time t: the outputs after the periodic update."""
    autopilot, _, frame, _ = setup
    ctx = autopilot.CreateDefaultContext()
    ctx.SetTime(t)
    cmd = np.concatenate([q_cmd, np.zeros(3), [0.0, 1.0]])
    autopilot.GetInputPort("guidance_command").FixValue(ctx, cmd)
    nav = msg.NavSolution.make(t, frame.p_L_from_I(p_I), frame.v_L_from_I(v_I), q_LB,
                               np.asarray(w_B, float), valid=valid)
    autopilot.GetInputPort("nav_solution").FixValue(ctx, nav)
    ctx.SetDiscreteState(autopilot.EvalUniquePeriodicDiscreteUpdate(ctx))
    return tuple(autopilot.GetOutputPort(name).Eval(ctx).copy()
                 for name in ("tvc_command", "roll_torque", "racs_torque"))


def _above_pad(frame, altitude_m):
    """A point straight above the pad (well above the aerodynamic ceiling for 200 km)."""
    p = np.array(frame.p_IL_I)
    return p * (1.0 + altitude_m / np.linalg.norm(p))


def test_pitch_error_in_first_stage_burn_gives_the_restoring_deflection(setup):
    """+1 deg about Z_B at t = 30 s, 200 km up (q = 0): delta_pitch = I_yy alpha / (F l) with
    alpha = -wn1^2 * 1 deg, from the nominal schedules (hand computation)."""
    _, veh, frame, gains = setup
    t = 30.0
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 0, 1], DEG))
    tvc, roll, racs = _outputs(setup, t, q, _above_pad(frame, 200e3), np.array([0.0, 0, 7000]))
    i = veh.index(t)
    wn = gains.tvc_natural_frequency_rad_s[0]
    expected = veh.Iyy[i] * (-wn**2 * DEG) / (veh.thrust_at(t) * veh.arm_m[i])
    assert expected < 0.0
    assert tvc[0] == pytest.approx(expected, rel=1e-12)
    assert tvc[1] == pytest.approx(0.0, abs=1e-15)
    assert roll[0] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(racs, 0.0)  # the nozzle steers, the 3-axis RACS is idle


def test_yaw_error_in_first_stage_burn_gives_the_restoring_deflection(setup):
    """+1 deg about Y_B at t = 30 s (q = 0): delta_yaw = -I_yy wn1^2 (1 deg) / (F l)."""
    _, veh, frame, gains = setup
    t = 30.0
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 1, 0], DEG))
    tvc, _, _ = _outputs(setup, t, q, _above_pad(frame, 200e3), np.zeros(3))
    i = veh.index(t)
    wn = gains.tvc_natural_frequency_rad_s[0]
    assert tvc[1] == pytest.approx(-veh.Iyy[i] * wn**2 * DEG / (veh.thrust_at(t) * veh.arm_m[i]),
                                   rel=1e-12)
    assert tvc[1] < 0.0
    assert tvc[0] == pytest.approx(0.0, abs=1e-15)


def test_rate_damping_and_roll_channel_in_first_stage_burn(setup):
    """A body rate (0.002, 0, 0.02) rad/s with no attitude error: delta_pitch =
    -I_yy 2 zeta wn1 w_z / (F l); roll torque -I_xx 2 zeta_R wn_R w_x (below the torque limit);
    at w_x = 0.01 rad/s the roll torque (-1029 N m by hand) is clipped to -300 N m."""
    _, veh, frame, gains = setup
    t = 30.0
    w = np.array([0.002, 0.0, 0.02])
    tvc, roll, _ = _outputs(setup, t, Q_CMD, _above_pad(frame, 200e3), np.zeros(3), w_B=w)
    i = veh.index(t)
    wn = gains.tvc_natural_frequency_rad_s[0]
    kd = 2 * gains.tvc_damping * wn
    assert tvc[0] == pytest.approx(-veh.Iyy[i] * kd * w[2] / (veh.thrust_at(t) * veh.arm_m[i]),
                                   rel=1e-12)
    kd_roll = 2 * gains.racs_damping * gains.racs_natural_frequency_rad_s
    assert abs(veh.Ixx[i] * kd_roll * w[0]) < gains.racs_max_torque_N_m
    assert roll[0] == pytest.approx(-veh.Ixx[i] * kd_roll * w[0], rel=1e-12)
    _, roll, _ = _outputs(setup, t, Q_CMD, _above_pad(frame, 200e3), np.zeros(3),
                          w_B=[0.01, 0.0, 0.0])
    assert roll[0] == -gains.racs_max_torque_N_m


def test_aerodynamic_instability_raises_the_pitch_stiffness(setup):
    """At 10 km and 400 m/s inertial vertical speed: delta = -I_yy (wn^2 + q k_a) a / (F l),
    q from the nominal atmosphere and the Earth-relative speed (computed here independently),
    k_a the nominal aero_instability; larger than the vacuum command."""
    _, veh, frame, gains = setup
    t = 30.0
    p_I = _above_pad(frame, 10e3)
    v_I = 400.0 * p_I / np.linalg.norm(p_I)
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 0, 1], DEG))
    tvc, _, _ = _outputs(setup, t, q, p_I, v_I)
    _, _, h = geodetic_from_xyz(*p_I)
    _, _, rho, sound = default_table().at(h)
    v_rel = v_I - np.cross([0.0, 0.0, OMEGA_E_RAD_S], p_I)
    speed = np.linalg.norm(v_rel)
    qbar = 0.5 * rho * speed**2
    k_aero = qbar * veh.aero_instability(t, speed / sound)
    assert k_aero > 0.0
    i = veh.index(t)
    wn = gains.tvc_natural_frequency_rad_s[0]
    expected = -veh.Iyy[i] * (wn**2 + k_aero) * DEG / (veh.thrust_at(t) * veh.arm_m[i])
    assert tvc[0] == pytest.approx(expected, rel=1e-9)
    vacuum = -veh.Iyy[i] * wn**2 * DEG / (veh.thrust_at(t) * veh.arm_m[i])
    assert tvc[0] < vacuum


def test_coast_uses_the_racs_not_the_nozzle(setup):
    """t = 210 s (Z23 burnt out, Z9 not lit): no TVC command; a 0.1 deg pitch error gives
    the RACS torque -I_yy wn_R^2 (0.1 deg) about Z (hand computation, below the limit)."""
    _, veh, frame, gains = setup
    t = 210.0
    tl = veh.timeline.solid_stages
    assert tl[1].burnout_s < t < tl[2].ignition_s
    a = 0.1 * DEG
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 0, 1], a))
    tvc, roll, racs = _outputs(setup, t, q, _above_pad(frame, 200e3), np.zeros(3))
    np.testing.assert_array_equal(tvc, 0.0)
    np.testing.assert_array_equal(roll, 0.0)
    i = veh.index(t)
    expected = -veh.Iyy[i] * gains.racs_natural_frequency_rad_s**2 * a
    assert abs(expected) < gains.racs_max_torque_N_m
    np.testing.assert_allclose(racs, [0.0, 0.0, expected], rtol=1e-12, atol=1e-12)


def test_coast_slew_is_rate_limited_and_torque_clipped_per_axis(setup):
    """A 10 deg error about u = (1, 1, 1)/sqrt 3 in the coast: the rate command is capped at
    racs_max_rate, so alpha = -2 zeta_R wn_R max_rate u (hand computation); the roll torque
    I_xx alpha_x is below 300 N m, pitch and yaw (I_yy alpha) are clipped to -300 N m."""
    _, veh, frame, gains = setup
    t = 210.0
    u = np.ones(3) / math.sqrt(3.0)
    q = quat_multiply(Q_CMD, quat_from_axis_angle(u, 10 * DEG))
    tvc, _, racs = _outputs(setup, t, q, _above_pad(frame, 200e3), np.zeros(3))
    np.testing.assert_array_equal(tvc, 0.0)
    i = veh.index(t)
    kd = 2 * gains.racs_damping * gains.racs_natural_frequency_rad_s
    alpha = -kd * math.radians(gains.racs_max_rate_deg_s) * u
    limit = gains.racs_max_torque_N_m
    assert abs(veh.Ixx[i] * alpha[0]) < limit < abs(veh.Iyy[i] * alpha[1])
    np.testing.assert_allclose(racs, [veh.Ixx[i] * alpha[0], -limit, -limit], rtol=1e-12)


def test_invalid_navigation_commands_nothing(setup):
    _, _, frame, _ = setup
    q = quat_multiply(Q_CMD, quat_from_axis_angle([0, 0, 1], DEG))
    outs = _outputs(setup, 30.0, q, _above_pad(frame, 200e3), np.zeros(3), valid=False)
    for out in outs:
        np.testing.assert_array_equal(out, 0.0)


# -- the float update against the numpy update it replaced -----------------------------------


def _attitude_error_numpy(q_LB_cmd, q_LB):
    q = quat_multiply(quat_conjugate(q_LB_cmd), q_LB)
    if q[0] < 0.0:
        q = -q
    s = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if s < 1e-12:
        return 2.0 * q[1:4]
    return (2.0 * math.atan2(s, q[0]) / s) * q[1:4]


def _desired_acceleration_numpy(theta, w_err, wn, zeta, stiffness_extra=0.0,
                                max_rate=math.inf):
    kd = 2.0 * zeta * wn
    w_des = -((wn * wn + stiffness_extra) / kd) * theta
    if max_rate < math.inf:
        n = np.linalg.norm(w_des)
        if n > max_rate:
            w_des *= max_rate / n
    return -kd * (w_err - w_des)


def _update_numpy(ap, t, nav, cmd, integral):
    """The numpy form of ``Autopilot._update`` (before the float rewrite), on the autopilot's
    own schedules: (tvc, roll, racs, integral)."""
    tvc, roll, racs = np.zeros(2), np.zeros(1), np.zeros(3)
    integral = integral.copy()
    if nav.valid:
        theta = _attitude_error_numpy(cmd[0:4], nav.q_LB)
        w_err = nav.w_IB_B - cmd[4:7]
        g, veh = ap._g, ap._veh
        thrust = veh.thrust_at(t) if t >= 0.0 else 0.0
        if thrust > 0.1 * veh.peak_thrust(t) and t < veh.t_s[-1]:
            i = veh.index(t)
            k = int(veh.stage[i])
            wn = g.tvc_natural_frequency_rad_s[min(k, len(g.tvc_natural_frequency_rad_s)) - 1]
            p_I = ap._p_IL + ap._R_IL @ nav.p_L
            v_I = ap._R_IL @ nav.v_L
            _, _, h = geodetic_from_xyz(float(p_I[0]), float(p_I[1]), float(p_I[2]))
            if h > veh.aero.ceiling_m:
                qbar, mach = 0.0, 0.0
            else:
                v_rel = v_I - OMEGA_E_RAD_S * np.array([-p_I[1], p_I[0], 0.0])
                _, _, rho, a = ap._atm.at(h)
                speed = float(np.linalg.norm(v_rel))
                qbar, mach = 0.5 * rho * speed * speed, speed / a
            unstable = max(qbar * veh.aero_instability(t, mach), 0.0) if qbar > 0 else 0.0
            alpha = _desired_acceleration_numpy(theta, w_err, wn, g.tvc_damping, unstable)
            effectiveness = thrust * veh.arm_m[i] / veh.Iyy[i]
            tvc[0] = alpha[2] / effectiveness
            tvc[1] = alpha[1] / effectiveness
            a_roll = _desired_acceleration_numpy(theta, w_err, g.racs_natural_frequency_rad_s,
                                                 g.racs_damping)[0]
            roll[0] = np.clip(veh.Ixx[i] * a_roll, -g.racs_max_torque_N_m,
                              g.racs_max_torque_N_m)
        elif t >= 0.0:
            if t < veh.t_s[-1]:
                i = veh.index(t)
                ixx, iyy = veh.Ixx[i], veh.Iyy[i]
            else:
                ixx, iyy = ap._ixx_top, ap._iyy_top
            alpha = _desired_acceleration_numpy(theta, w_err, g.racs_natural_frequency_rad_s,
                                                g.racs_damping, max_rate=ap._racs_max_rate_rad_s)
            if cmd[msg.GUIDANCE_COMMAND.index("throttle")] > 0.5:
                integral = integral + theta * ap._period
                wn = g.racs_natural_frequency_rad_s
                alpha = alpha - 0.3 * wn**3 * integral
            else:
                integral = np.zeros(3)
            racs = np.clip(np.array([ixx, iyy, iyy]) * alpha, -g.racs_max_torque_N_m,
                           g.racs_max_torque_N_m)
    return tvc, roll, racs, integral


def test_update_equals_the_numpy_update_bitwise(setup):
    """4000 random samples over the whole flight (pad, every burn, the tail-offs and coasts,
    the upper stage), in and above the atmosphere, with and without the upper stage's engine
    and with invalid navigation: the outputs and the integral equal the numpy form's bits."""
    autopilot, veh, frame, _ = setup
    rng = np.random.default_rng(16)
    ctx = autopilot.CreateDefaultContext()
    branches = set()
    for _ in range(4000):
        t = float(rng.uniform(-2.0, veh.t_s[-1] + 300.0))
        q_cmd = rng.normal(size=4)
        q_cmd /= np.linalg.norm(q_cmd)
        q = quat_multiply(q_cmd, quat_from_rotation_vector(rng.normal(size=3)
                                                           * 10.0 ** rng.uniform(-6, 0)))
        cmd = np.concatenate([q_cmd, rng.normal(size=3) * 0.01,
                              [float(rng.random() < 0.5), 2.0]])
        altitude = float(rng.choice([rng.uniform(0.0, 160e3), rng.uniform(0.0, 400e3)]))
        p_I = _above_pad(frame, altitude) + rng.normal(size=3) * 1e4
        v_I = rng.normal(size=3) * 2000.0
        nav = msg.NavSolution.make(t, frame.p_L_from_I(p_I), frame.v_L_from_I(v_I), q,
                                   rng.normal(size=3) * 0.02, valid=bool(rng.random() < 0.97))
        integral = rng.normal(size=3) * 0.01
        ctx.SetTime(t)
        autopilot.GetInputPort("guidance_command").FixValue(ctx, cmd)
        autopilot.GetInputPort("nav_solution").FixValue(ctx, nav)
        ctx.get_mutable_discrete_state(3).SetFromVector(integral)
        new = autopilot.EvalUniquePeriodicDiscreteUpdate(ctx)
        ref = _update_numpy(autopilot, t, nav, cmd, integral)
        for group, expected in enumerate(ref):
            got = new.get_vector(group).get_value()
            np.testing.assert_array_equal(got.view(np.uint64), expected.view(np.uint64))
        branches.add((nav.valid, bool(ref[0].any()), bool(ref[2].any()),
                      bool((ref[3] != integral).any())))
    assert len(branches) >= 4  # nozzle, RACS with and without the integral, nothing
