"""Terminal steering: the linear-tangent frame and law, the batched prediction, the terminal
residuals and the Newton solve, on small synthetic problems."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lvnav.analysis.orbit import flight_path_angle, state_from_elements
from lvnav.control.steering import (
    SteeringFrame,
    TerminalTarget,
    newton_step,
    params_from_direction,
    predict,
    solve,
    terminal_residuals,
    thrust_direction,
)
from lvnav.earth import A_M, gravitation

P_LEO, V_LEO = state_from_elements([A_M + 300e3, 0.01, math.radians(69.5), 1.0, 0.5, 0.3])
H_LEO = np.cross(P_LEO, V_LEO) / np.linalg.norm(np.cross(P_LEO, V_LEO))


def _frame():
    return SteeringFrame.at(P_LEO, H_LEO, 100.0)


def _constant(a):
    return lambda t: np.full(np.shape(t), float(a))


def _reference(p, v, t0, tf, accel_of=None):
    """Independent reference: DOP853 on central + J2 gravity (+ a thrust acceleration)."""

    def f(t, y):
        a = gravitation(y[0:3], 2)
        if accel_of is not None:
            a = a + accel_of(t)
        return np.concatenate([y[3:6], a])

    sol = solve_ivp(f, (t0, tf), np.concatenate([p, v]), method="DOP853", rtol=1e-12,
                    atol=1e-6)
    return sol.y[0:3, -1], sol.y[3:6, -1]


# -- the frame and the law ------------------------------------------------------------------


def test_frame_is_orthonormal_with_z_the_normal_and_y_up_in_the_plane():
    """z = plane normal, y = the position's in-plane direction, x = z x y downrange. With x
    downrange, y up and z the angular momentum, the triad is left-handed (x x y = -z, since
    downrange x up = -h): the documented convention, not a right-handed frame."""
    n = H_LEO + np.array([0.0, 0.01, 0.0])  # a target plane slightly off the current one
    n = n / np.linalg.norm(n)
    fr = SteeringFrame.at(P_LEO, 3.0 * n, 100.0)  # any length of normal
    M = np.column_stack([fr.x_I, fr.y_I, fr.z_I])
    np.testing.assert_allclose(M.T @ M, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(fr.z_I, n, atol=1e-15)
    np.testing.assert_allclose(np.cross(fr.z_I, fr.y_I), fr.x_I, atol=1e-15)
    assert fr.y_I @ P_LEO > 0.99 * np.linalg.norm(P_LEO)  # up at the position
    in_plane = P_LEO - (P_LEO @ n) * n  # the position's component in the target plane
    np.testing.assert_allclose(fr.y_I, in_plane / np.linalg.norm(in_plane), atol=1e-15)
    assert fr.x_I @ V_LEO > 0.99 * np.linalg.norm(V_LEO)  # downrange for the prograde motion
    assert np.linalg.det(M) == pytest.approx(-1.0, abs=1e-14)
    assert fr.t_ref_s == 100.0


def test_thrust_direction_zero_params_is_x_and_unit_norm():
    fr = _frame()
    np.testing.assert_allclose(thrust_direction(np.zeros(4), fr, 150.0)[0], fr.x_I, atol=1e-15)
    rng = np.random.default_rng(3)
    params = rng.normal(size=(20, 4)) * [1.0, 0.01, 0.2, 0.001]
    u = thrust_direction(params, fr, 130.0)
    assert u.shape == (20, 3)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-14)


def test_thrust_direction_linear_tangent_angles():
    """A = tan 30 deg: 30 deg above x in the (x, y) plane; with B, tan(theta) = A + B tau
    and psi = C + D tau out of plane (definition of the law, evaluated by hand)."""
    fr = _frame()
    u = thrust_direction(np.array([math.tan(math.radians(30.0)), 0, 0, 0]), fr, 0.0)[0]
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    np.testing.assert_allclose(u, c * fr.x_I + s * fr.y_I, atol=1e-15)
    tau = 20.0
    A, B, C, D = 0.2, 0.01, 0.05, -0.001
    u = thrust_direction(np.array([A, B, C, D]), fr, fr.t_ref_s + tau)[0]
    theta, psi = math.atan(A + B * tau), C + D * tau
    assert math.asin(u @ fr.z_I) == pytest.approx(psi, abs=1e-14)
    assert math.atan2(u @ fr.y_I, u @ fr.x_I) == pytest.approx(theta, abs=1e-14)


@pytest.mark.parametrize("u", [[1.0, 0.0, 0.0], [0.8, 0.5, 0.1], [0.3, -0.9, -0.2],
                               [0.1, 0.95, 0.05]])
def test_params_from_direction_round_trips(u):
    fr = _frame()
    u_xyz = np.array(u) / np.linalg.norm(u)
    u_I = u_xyz @ np.vstack([fr.x_I, fr.y_I, fr.z_I])
    params = params_from_direction(u_I, fr)
    assert params[1] == 0.0 and params[3] == 0.0
    np.testing.assert_allclose(thrust_direction(params, fr, fr.t_ref_s)[0], u_I, atol=1e-14)


# -- prediction -----------------------------------------------------------------------------


def test_coast_prediction_matches_an_independent_j2_integration():
    """Zero thrust acceleration over 200 s: the RK4 prediction equals DOP853 on the same
    central + J2 gravity to 1 m and 1 mm/s."""
    p, v = predict(P_LEO, V_LEO, 0.0, 200.0, np.zeros((2, 4)), _frame(), _constant(0.0))
    p_ref, v_ref = _reference(P_LEO, V_LEO, 0.0, 200.0)
    assert p.shape == (2, 3)
    for row in range(2):
        assert np.linalg.norm(p[row] - p_ref) < 1.0
        assert np.linalg.norm(v[row] - v_ref) < 1e-3


def test_thrust_adds_the_integral_of_its_acceleration_along_x():
    """Far from the Earth (1e6 km, gravity gradient ~1e-13 /s^2) the gravity felt on the
    thrusting and the coasting paths is the same, so the powered minus the coast prediction is
    the closed form: dv = a T x, dp = a T^2 / 2 x (A = B = C = D = 0, constant a), and the
    rocket equation dv = c ln(m0 / m_f) for a = F / (m0 - mdot t), along x and 30 deg up."""
    p0 = np.array([1e9, 2e8, -3e8])
    v0 = np.array([100.0, -50.0, 20.0])
    fr = SteeringFrame.at(p0, np.array([0.0, 0.3, 1.0]), 0.0)
    T, a = 100.0, 20.0
    params = np.vstack([np.zeros(4), [math.tan(math.radians(30.0)), 0, 0, 0]])
    p_c, v_c = predict(p0, v0, 0.0, T, params, fr, _constant(0.0))
    p_t, v_t = predict(p0, v0, 0.0, T, params, fr, _constant(a))
    np.testing.assert_allclose(v_t[0] - v_c[0], a * T * fr.x_I, rtol=0, atol=1e-6 * a * T)
    np.testing.assert_allclose(p_t[0] - p_c[0], 0.5 * a * T**2 * fr.x_I, rtol=0,
                               atol=1e-6 * 0.5 * a * T**2)
    up30 = math.cos(math.radians(30.0)) * fr.x_I + math.sin(math.radians(30.0)) * fr.y_I
    np.testing.assert_allclose(v_t[1] - v_c[1], a * T * up30, rtol=0, atol=1e-6 * a * T)
    # a rocket: F = 1e5 N, m0 = 1e4 kg, mdot = 50 kg/s for 100 s
    F, m0, mdot = 1e5, 1e4, 50.0
    p_r, v_r = predict(p0, v0, 0.0, T, params, fr, lambda t: F / (m0 - mdot * np.asarray(t)))
    dv = (F / mdot) * math.log(m0 / (m0 - mdot * T))
    np.testing.assert_allclose(v_r[0] - v_c[0], dv * fr.x_I, rtol=0, atol=1e-6 * dv)
    np.testing.assert_allclose(v_r[1] - v_c[1], dv * up30, rtol=0, atol=1e-6 * dv)


def test_prediction_with_no_time_left_returns_the_state():
    p, v = predict(P_LEO, V_LEO, 50.0, 50.0, np.zeros((3, 4)), _frame(), _constant(10.0))
    np.testing.assert_array_equal(p, np.tile(P_LEO, (3, 1)))
    np.testing.assert_array_equal(v, np.tile(V_LEO, (3, 1)))


def _predict_numpy(p_I, v_I, t0_s, tf_s, params, frame, thrust_acceleration, n_zonal=2,
                   step_s=2.0):
    """The batched numpy form of ``predict`` that the float integration replaced (reference)."""
    params = np.atleast_2d(params)
    n = params.shape[0]
    p = np.tile(np.asarray(p_I, float), (n, 1))
    v = np.tile(np.asarray(v_I, float), (n, 1))
    span = tf_s - t0_s
    if span <= 0.0:
        return p, v
    steps = max(1, int(np.ceil(span / step_s)))
    h = span / steps
    times = t0_s + h * np.arange(steps + 1)
    mids = times[:-1] + 0.5 * h
    a_nodes = thrust_acceleration(times)
    a_mids = thrust_acceleration(mids)

    def accel(pp, t, a_t):
        return gravitation(pp, n_zonal) + a_t * thrust_direction(params, frame, t)

    for k in range(steps):
        t = times[k]
        k1v = accel(p, t, a_nodes[k])
        k1p = v
        k2v = accel(p + 0.5 * h * k1p, t + 0.5 * h, a_mids[k])
        k2p = v + 0.5 * h * k1v
        k3v = accel(p + 0.5 * h * k2p, t + 0.5 * h, a_mids[k])
        k3p = v + 0.5 * h * k2v
        k4v = accel(p + h * k3p, t + h, a_nodes[k + 1])
        k4p = v + h * k3v
        p = p + (h / 6.0) * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
        v = v + (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return p, v


def test_prediction_equals_the_batched_numpy_integration_bitwise():
    """120 random problems (50 to 400 km up, any direction and speed, spans from 0.1 to 250 s,
    5 parameter rows, a rocket's rising acceleration, every onboard zonal degree): the float
    integration gives the batched numpy form's bits."""
    rng = np.random.default_rng(16)
    degrees = set()
    for _ in range(120):
        d = rng.normal(size=3)
        p = (A_M + rng.uniform(50e3, 400e3)) * d / np.linalg.norm(d)
        v = rng.normal(size=3) * 3000.0
        fr = SteeringFrame.at(p, rng.normal(size=3), rng.uniform(0.0, 100.0))
        params = rng.normal(size=(5, 4)) * [0.5, 0.01, 0.1, 0.001]
        t0 = rng.uniform(0.0, 200.0)
        tf = t0 + rng.uniform(0.1, 250.0)
        F, m0, mdot = rng.uniform(1e4, 1e6), rng.uniform(2e4, 1e5), rng.uniform(10.0, 300.0)

        def acc(t, t0=t0, F=F, m0=m0, mdot=mdot):
            return F / (m0 - mdot * np.clip(np.asarray(t) - t0, 0.0, 0.9 * m0 / mdot))

        nz = int(rng.choice([0, 2, 3, 4]))
        degrees.add(nz)
        p_new, v_new = predict(p, v, t0, tf, params, fr, acc, n_zonal=nz)
        p_ref, v_ref = _predict_numpy(p, v, t0, tf, params, fr, acc, n_zonal=nz)
        assert p_new.shape == v_new.shape == (5, 3)
        np.testing.assert_array_equal(p_new.view(np.uint64), p_ref.view(np.uint64))
        np.testing.assert_array_equal(v_new.view(np.uint64), v_ref.view(np.uint64))
    assert degrees == {0, 2, 3, 4}


# -- residuals and the solve -----------------------------------------------------------------


def _target_state(target, speed, along):
    """A state at the target radius and flight-path angle, in the target plane."""
    z = target.plane_normal_I
    y = along - (along @ z) * z
    y /= np.linalg.norm(y)
    x = np.cross(z, y)
    g = target.flight_path_angle_rad
    return target.radius_m * y, speed * (math.cos(g) * x + math.sin(g) * y)


def test_residuals_vanish_on_the_target_and_scale_as_documented():
    target = TerminalTarget(A_M + 200e3, math.radians(2.0), H_LEO)
    p, v = _target_state(target, 7500.0, P_LEO)
    np.testing.assert_allclose(terminal_residuals(p[None], v[None], target), [[0, 0, 0, 0]],
                               atol=1e-9)
    # 1 km high, 1 m/s out of plane: (1, ~0, 0, 1) in the scaled units (km, mrad, km, m/s)
    res = terminal_residuals((p * (1.0 + 1e3 / np.linalg.norm(p)))[None], (v + H_LEO)[None],
                             target)
    np.testing.assert_allclose(res, [[1.0, 0.0, 0.0, 1.0]], atol=1e-5)
    # 1 mrad steeper flight path: (0, 1, 0, 0)
    g = target.flight_path_angle_rad + 1e-3
    x = np.cross(H_LEO, p / np.linalg.norm(p))
    v2 = 7500.0 * (math.cos(g) * x + math.sin(g) * p / np.linalg.norm(p))
    np.testing.assert_allclose(terminal_residuals(p[None], v2[None], target), [[0, 1, 0, 0]],
                               atol=1e-6)


def _synthetic(tilt_rad):
    """150 km up, 3 km/s horizontal, 20 m/s^2 for 120 s, target +50 km at gamma = 0 in the
    initial plane turned by ``tilt_rad`` about the position vector. (+100 km, as a first draft
    of this problem had it, is out of reach: 120 s at 20 m/s^2 cannot climb 100 km and level
    off; the best solve stops 40 km short.)"""
    r0 = A_M + 150e3
    p = np.array([r0, 0.0, 0.0])
    v = np.array([0.0, 3000.0, 0.0])
    n = np.array([0.0, -math.sin(tilt_rad), math.cos(tilt_rad)])  # h = z turned about x
    return p, v, TerminalTarget(r0 + 50e3, 0.0, n)


@pytest.mark.parametrize("tilt_deg", [0.0, 0.2])
def test_solve_converges_and_the_burnout_meets_the_target(tilt_deg):
    """Newton from 'pitched 30 deg up' to |residual| < 1e-3; the predicted burnout (and an
    independent DOP853 flight under the solved law) meets radius, gamma and plane."""
    p, v, target = _synthetic(math.radians(tilt_deg))
    fr = SteeringFrame.at(p, target.plane_normal_I, 0.0)
    acc = _constant(20.0)
    guess = params_from_direction(math.cos(0.5) * fr.x_I + math.sin(0.5) * fr.y_I, fr)
    params, norm = solve(p, v, 0.0, 120.0, guess, fr, target, acc, iterations=20)
    assert norm < 1e-3
    pf, vf = predict(p, v, 0.0, 120.0, params, fr, acc)
    n = target.plane_normal_I
    for pp, vv, tol in [(pf[0], vf[0], 1.0),
                        _reference(p, v, 0.0, 120.0,
                                   lambda t: 20.0 * thrust_direction(params, fr, t)[0])
                        + (5.0,)]:
        assert abs(np.linalg.norm(pp) - target.radius_m) < tol
        assert abs(flight_path_angle(pp, vv)) < 2e-6 * tol
        assert abs(pp @ n) < tol
        assert abs(vv @ n) < 1e-2 * tol
    if tilt_deg:
        assert abs(params[2]) > 1e-4  # the plane change is steered out of plane


def test_chord_steps_on_a_reused_jacobian_converge_with_one_prediction_each():
    """guidance.jacobian_refresh_cycles > 1: once Newton steps from 'pitched 30 deg up' are
    within a unit of scaled residual, chord steps on the last Jacobian converge (below 1e-6 in
    ten, each a factor 3 smaller down to the rounding floor). Each chord step's residual is
    that of the nominal trajectory alone: the full step's at the same parameters to rounding
    (numpy's product of one row with the plane normal rounds unlike five rows'); it returns
    the Jacobian it was given."""
    p, v, target = _synthetic(math.radians(0.2))
    fr = SteeringFrame.at(p, target.plane_normal_I, 0.0)
    acc = _constant(20.0)
    params = params_from_direction(math.cos(0.5) * fr.x_I + math.sin(0.5) * fr.y_I, fr)
    for _ in range(12):
        params, norm, J = newton_step(p, v, 0.0, 120.0, params, fr, target, acc)
        if norm < 1.0:
            break
    assert norm < 1.0 and J.shape == (4, 4)
    norms = []
    for _ in range(10):
        _, full_norm, _ = newton_step(p, v, 0.0, 120.0, params, fr, target, acc)
        params, norm, J_used = newton_step(p, v, 0.0, 120.0, params, fr, target, acc,
                                           jacobian=J)
        assert J_used is J
        assert norm == pytest.approx(full_norm, rel=1e-12, abs=1e-14)
        norms.append(norm)
    assert norms[-1] < 1e-6
    # linear convergence down to the rounding floor (~1e-12)
    assert all(b < a / 3.0 for a, b in zip(norms[:-1], norms[1:], strict=True) if a > 1e-9)
