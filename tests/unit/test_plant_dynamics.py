"""The plant's model terms (lvnav.vehicle.dynamics) against closed forms, without Drake.

References, one per test: the rotation of a unit quaternion (lvnav.frames); the Hamilton product
1/2 q (x) (0, w); Earth's rate and the centripetal acceleration of a point fixed to the
rotating Earth; Newton's law; Euler's equation for an axisymmetric body (torque-free: |J w|
and the kinetic energy are conserved and the transverse rate turns at (Iyy - Ixx)/Iyy w_x);
the moment r x F of the thrust at the pivot and of the aerodynamic force at the centre of
pressure; the exit-pressure loss and the rocket mass flow.
"""

import math

import numpy as np
import pytest

from lvnav.earth import G0_M_S2, OMEGA_E_RAD_S
from lvnav.frames import quat_multiply, quat_to_rotmat
from lvnav.models.standard_atmosphere import default_table
from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor
from lvnav.vehicle import dynamics as dyn

RNG = np.random.default_rng(15)
EPS = 1e-15


def _matrix(R_IB):
    return np.array(R_IB).reshape(3, 3)


def _random_attitude():
    q = RNG.normal(size=4)
    return q / np.linalg.norm(q), RNG.normal(0.0, 0.1, 3)


def _aero(ca=0.3, cn=2.0, cp_station_m=12.0, pitch_damping=0.0, ceiling_m=100e3):
    """Constant coefficients, so that the loads have a closed form."""
    return AeroModel(reference_area_m2=3.0, reference_length_m=30.0, mach=(0.0, 10.0),
                     alpha_rad=(0.0, 1.0), axial=((ca, ca), (ca, ca)),
                     normal=((cn, cn), (cn, cn)), cp_station_m=(cp_station_m, cp_station_m),
                     pitch_damping=pitch_damping, ceiling_m=ceiling_m)


# -- attitude ------------------------------------------------------------------------------


def test_body_rotation_normalises_and_matches_the_frames_rotation():
    """R_IB of q / |q| is lvnav.frames.quat_to_rotmat's, orthonormal with determinant 1."""
    for _ in range(20):
        q, _ = _random_attitude()
        q_n, R_IB = dyn.body_rotation(*(1.3 * q))
        np.testing.assert_allclose(q_n, q, atol=4 * EPS)
        R = _matrix(R_IB)
        np.testing.assert_allclose(R, quat_to_rotmat(q), atol=4 * EPS)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=4 * EPS)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=4 * EPS)


def test_quat_rate_is_half_q_times_the_rate_and_keeps_the_norm_to_first_order():
    """dq/dt = 1/2 q (x) (0, w); q . dq/dt = 0, so |q| is constant to first order."""
    for _ in range(20):
        q, w = _random_attitude()
        dq = np.array(dyn.quat_rate(*q, *w))
        np.testing.assert_allclose(dq, 0.5 * quat_multiply(q, np.r_[0.0, w]), atol=EPS)
        assert abs(q @ dq) < 4 * EPS


def test_earth_rate_in_body_axes_is_the_earth_rate_in_inertial_axes():
    """R_IB w_IE_B = (0, 0, omega_E)."""
    q, _ = _random_attitude()
    _, R_IB = dyn.body_rotation(*q)
    np.testing.assert_allclose(_matrix(R_IB) @ dyn.earth_rate_B(R_IB), [0, 0, OMEGA_E_RAD_S],
                               atol=1e-19)


def test_pad_motion_is_the_centripetal_acceleration_and_senses_minus_gravity():
    """Clamped to the Earth: v = w x p, a = w x v = w x (w x p), f = a - g, f_B = R_BI f_I."""
    q, _ = _random_attitude()
    _, R_IB = dyn.body_rotation(*q)
    w_IE = np.array([0.0, 0.0, OMEGA_E_RAD_S])
    p = np.array([4.0e6, 4.5e6, 1.0e6])
    v = np.cross(w_IE, p)
    g = (-1.0, -2.0, -9.0)
    w_B, a_I, f_I, f_B = dyn.pad_motion(R_IB, tuple(v), g)
    np.testing.assert_allclose(a_I, np.cross(w_IE, np.cross(w_IE, p)), rtol=1e-14)
    np.testing.assert_allclose(f_I, np.array(a_I) - g, rtol=1e-15)
    np.testing.assert_allclose(_matrix(R_IB) @ f_B, f_I, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(_matrix(R_IB) @ w_B, w_IE, atol=1e-19)


# -- rigid-body equations ------------------------------------------------------------------


def test_translation_is_gravity_plus_the_rotated_specific_force():
    """Newton: dv/dt = g + R_IB F_B / m; no force gives free fall, dv/dt = g."""
    q, _ = _random_attitude()
    _, R_IB = dyn.body_rotation(*q)
    g = (1.0, -2.0, -9.5)
    F_B = (2.0e6, -3.0e4, 1.0e4)
    f_B, f_I, a_I = dyn.translational_acceleration(g, R_IB, F_B, 1.0e5)
    np.testing.assert_allclose(f_B, np.array(F_B) / 1.0e5, rtol=1e-15)
    np.testing.assert_allclose(f_I, _matrix(R_IB) @ f_B, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(a_I, np.array(g) + f_I, rtol=1e-15)
    assert dyn.translational_acceleration(g, R_IB, (0.0, 0.0, 0.0), 1.0e5)[2] == g


def test_euler_equation_gives_the_torque_over_the_inertia_at_rest():
    """J dw/dt = M at w = 0."""
    dw = dyn.euler_rates_axisymmetric((1.0e3, -2.0e4, 3.0e4), (0.0, 0.0, 0.0), 5.0e4, 2.0e6)
    np.testing.assert_allclose(dw, [1.0e3 / 5.0e4, -2.0e4 / 2.0e6, 3.0e4 / 2.0e6], rtol=1e-15)


def test_torque_free_euler_equation_conserves_angular_momentum_and_energy():
    """Torque-free: d|J w|^2/dt = 2 (J w) . (J dw/dt) = 0 and d(w . J w)/dt = 0 exactly;
    integrated (RK4) over two precession periods, the axial rate is constant, the transverse
    rate turns at Omega = (Iyy - Ixx)/Iyy w_x, and |J w| holds to 1e-12."""
    ixx, iyy = 5.0e4, 2.0e6
    J = np.array([ixx, iyy, iyy])
    for _ in range(20):
        w = RNG.normal(0.0, 0.3, 3)
        dw = np.array(dyn.euler_rates_axisymmetric((0.0, 0.0, 0.0), tuple(w), ixx, iyy))
        assert abs((J * w) @ (J * dw)) <= 1e-12 * np.linalg.norm(J * w) ** 2
        assert abs(w @ (J * dw)) <= 1e-12 * (w @ (J * w))

    def rate(w):
        return np.array(dyn.euler_rates_axisymmetric((0.0, 0.0, 0.0), tuple(w), ixx, iyy))

    w0 = np.array([0.5, 0.02, -0.01])
    omega = (iyy - ixx) / iyy * w0[0]
    h = 2.0 * (2.0 * math.pi / omega) / 4000
    w = w0.copy()
    for _ in range(4000):
        k1 = rate(w)
        k2 = rate(w + 0.5 * h * k1)
        k3 = rate(w + 0.5 * h * k2)
        k4 = rate(w + h * k3)
        w = w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = 4000 * h
    c, s = math.cos(omega * t), math.sin(omega * t)
    expected = [w0[0], c * w0[1] + s * w0[2], -s * w0[1] + c * w0[2]]
    np.testing.assert_allclose(w, expected, atol=1e-12)
    assert np.linalg.norm(J * w) == pytest.approx(np.linalg.norm(J * w0), rel=1e-12)


# -- thrust --------------------------------------------------------------------------------


def test_thrust_through_the_centre_of_mass_gives_no_moment():
    """Undeflected, aligned, pivot and centre of mass on the axis: F = (T, 0, 0), M = 0; a
    lateral pivot offset equal to the centre-of-mass offset is on the line too."""
    F, M = dyn.thrust_force_moment_B(2.0e6, (0.0, 0.0), (0.0, 0.0), 10.0, (0.0, 0.0), 25.0,
                                     (0.0, 0.0))
    assert F == (2.0e6, 0.0, 0.0) and M == (0.0, 0.0, 0.0)
    _, M = dyn.thrust_force_moment_B(2.0e6, (0.0, 0.0), (0.0, 0.0), 10.0, (0.01, -0.02), 25.0,
                                     (0.01, -0.02))
    assert M == (0.0, 0.0, 0.0)


def test_a_deflection_d_gives_the_moment_T_l_sin_d_about_the_right_axis():
    """Pivot a lever l aft of the centre of mass: pitch d gives F = T (cos d, -sin d, 0) and
    M = (0, 0, T l sin d); yaw d gives F = T (cos d, 0, sin d) and M = (0, T l sin d, 0)."""
    T, d, cg, pivot = 2.0e6, 0.02, 10.0, 25.0
    ell = pivot - cg
    F, M = dyn.thrust_force_moment_B(T, (d, 0.0), (0.0, 0.0), cg, (0.0, 0.0), pivot, (0.0, 0.0))
    np.testing.assert_allclose(F, [T * math.cos(d), -T * math.sin(d), 0.0], rtol=1e-15)
    np.testing.assert_allclose(M, [0.0, 0.0, T * ell * math.sin(d)], rtol=1e-15)
    F, M = dyn.thrust_force_moment_B(T, (0.0, d), (0.0, 0.0), cg, (0.0, 0.0), pivot, (0.0, 0.0))
    np.testing.assert_allclose(F, [T * math.cos(d), 0.0, T * math.sin(d)], rtol=1e-15)
    np.testing.assert_allclose(M, [0.0, T * ell * math.sin(d), 0.0], rtol=1e-15)


def test_misalignment_adds_to_the_deflection_and_the_force_keeps_its_magnitude():
    """The nozzle axis is turned by deflection + misalignment; |F| = T for any angles."""
    T = 1.0e6
    args = (10.0, (0.003, -0.002), 25.0, (0.001, 0.004))
    F1, M1 = dyn.thrust_force_moment_B(T, (0.01, -0.02), (0.002, 0.001), *args)
    F2, M2 = dyn.thrust_force_moment_B(T, (0.012, -0.019), (0.0, 0.0), *args)
    np.testing.assert_allclose(F1, F2, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(M1, M2, rtol=1e-12, atol=1e-6)
    assert np.linalg.norm(F1) == pytest.approx(T, rel=1e-15)


def test_a_centre_of_mass_offset_gives_the_moment_of_the_axial_thrust_about_it():
    """Thrust T along X_B on the axis, centre of mass offset (c_y, c_z):
    M = r x F with r = (x, -c_y, -c_z): (0, -c_z T, c_y T)."""
    T, cy, cz = 2.0e6, 0.005, -0.003
    _, M = dyn.thrust_force_moment_B(T, (0.0, 0.0), (0.0, 0.0), 10.0, (cy, cz), 25.0, (0.0, 0.0))
    np.testing.assert_allclose(M, [0.0, -cz * T, cy * T], rtol=1e-15)


def test_solid_thrust_is_the_vacuum_thrust_less_the_exit_pressure_loss():
    """F = F_vac - p A_exit, mdot = F_vac / c_eff inside the burn; nothing outside it."""
    motor = SolidMotor((0.0, 10.0, 100.0), (3.0e6, 2.0e6, 1.0e6), 2800.0, 2.0)
    thrust, mdot = dyn.solid_thrust(motor, 55.0, 1.0e5)
    assert thrust == pytest.approx(1.5e6 - 2.0e5, rel=1e-15)
    assert mdot == pytest.approx(1.5e6 / 2800.0, rel=1e-15)
    assert dyn.solid_thrust(motor, -1.0, 1.0e5) == (0.0, 0.0)
    assert dyn.solid_thrust(motor, 100.5, 0.0) == (0.0, 0.0)


def test_liquid_thrust_follows_the_throttle_clipped_to_one():
    """F = throttle F_vac (throttle <= 1), mdot = F / (g0 Isp); off at zero throttle."""
    thrust, mdot = dyn.liquid_thrust(0.5, 2450.0, 315.0)
    assert thrust == 1225.0 and mdot == pytest.approx(1225.0 / (G0_M_S2 * 315.0), rel=1e-15)
    assert dyn.liquid_thrust(1.5, 2450.0, 315.0)[0] == 2450.0
    assert dyn.liquid_thrust(0.0, 2450.0, 315.0) == (0.0, 0.0)


# -- aerodynamics --------------------------------------------------------------------------


class _Factor:
    def factor(self, altitude_m):
        return 1.1


class _Wind:
    def __init__(self, enu):
        self.enu = enu

    def wind_enu(self, altitude_m, t_s=0.0):
        return self.enu


def test_no_air_above_the_ceiling():
    """At or above the aerodynamic ceiling there is no air, so no aerodynamic force."""
    table = default_table()
    assert dyn.air_at(100e3, 50.0, table, None, _Wind((5.0, 0.0, 0.0)), 100e3) is None
    assert dyn.air_at(150e3, 50.0, table, _Factor(), _Wind((5.0, 0.0, 0.0)), 100e3) is None
    assert dyn.air_at(99e3, 50.0, table, None, _Wind((5.0, 0.0, 0.0)), 100e3) is not None


def test_the_dispersed_density_is_the_table_density_times_the_run_factor():
    """rho = rho_table(h) (1 + delta(h)); pressure, sound speed and the wind are the table's
    and the wind model's."""
    table = default_table()
    _, p, rho, a = table.at(8000.0)
    air = dyn.air_at(8000.0, 20.0, table, _Factor(), _Wind((5.0, -3.0, 1.0)), 100e3)
    assert air == (p, rho * 1.1, a, (5.0, -3.0, 1.0))
    assert dyn.air_at(8000.0, 20.0, table, None, _Wind((0.0, 0.0, 0.0)), 100e3).density_kg_m3 \
        == rho


def test_a_vehicle_fixed_to_the_rotating_earth_in_still_air_has_no_airspeed():
    """The air rotates with the Earth: v = w_IE x p gives u = 0."""
    q, _ = _random_attitude()
    _, R_IB = dyn.body_rotation(*q)
    p = (4.0e6, 4.5e6, 1.0e6)
    v = tuple(np.cross([0.0, 0.0, OMEGA_E_RAD_S], p))
    u_B, airspeed = dyn.air_velocity_B(p, v, R_IB, (0.0, 0.0, 0.0), 0.3, 0.8)
    np.testing.assert_allclose(u_B, 0.0, atol=1e-9)
    assert airspeed < 1e-9


def test_the_wind_is_subtracted_in_local_east_north_up():
    """At latitude 0 and inertial longitude 0, east is +Y_I, north +Z_I and up +X_I; a body at
    rest in I, its axes along I's, sees u = v - w_IE x p - wind_I = (0, -omega_E p_x, 0)
    - (w_up, w_east, w_north)."""
    _, R_IB = dyn.body_rotation(1.0, 0.0, 0.0, 0.0)
    p = (6.4e6, 0.0, 0.0)
    u_B, airspeed = dyn.air_velocity_B(p, (0.0, 0.0, 0.0), R_IB, (5.0, -3.0, 1.0), 0.0, 0.0)
    np.testing.assert_allclose(u_B, [-1.0, -OMEGA_E_RAD_S * 6.4e6 - 5.0, 3.0], rtol=1e-14)
    assert airspeed == pytest.approx(np.linalg.norm(u_B), rel=1e-15)


def test_axial_flow_gives_the_axial_force_and_no_moment():
    """u_B = (V, 0, 0): F = (-C_A q S, 0, 0), q = rho V^2 / 2, alpha = 0, M = 0 (centre of
    mass on the axis)."""
    air = dyn.AirState(5.0e4, 0.5, 300.0, (0.0, 0.0, 0.0))
    loads = dyn.aerodynamic_loads((600.0, 0.0, 0.0), 600.0, air, _aero(), 10.0, (0.0, 0.0),
                                  (0.0, 0.01, 0.02))
    qbar = 0.5 * 0.5 * 600.0**2
    assert loads.dynamic_pressure_Pa == qbar and loads.mach == 2.0
    assert loads.force_B == (-0.3 * qbar * 3.0, 0.0, 0.0)
    assert loads.moment_B == (0.0, 0.0, 0.0) and loads.damping_moment_B is None
    assert loads.alpha_total_rad == 0.0


def test_the_normal_force_opposes_the_lateral_air_and_acts_at_the_centre_of_pressure():
    """Lateral air (v, w): F_lat = -C_N q S (v, w) / |(v, w)|; with the centre of pressure a
    lever l aft of the centre of mass, M = (0, l F_z, -l F_y) (r = (-l, 0, 0)): the nose turns
    into the air (statically stable). Total angle of attack atan2(|(v, w)|, u)."""
    air = dyn.AirState(5.0e4, 0.5, 300.0, (0.0, 0.0, 0.0))
    u_B = (300.0, 30.0, -40.0)
    V = float(np.linalg.norm(u_B))
    loads = dyn.aerodynamic_loads(u_B, V, air, _aero(cp_station_m=12.0), 10.0, (0.0, 0.0),
                                  (0.0, 0.0, 0.0))
    qs = 0.5 * 0.5 * V * V * 3.0
    np.testing.assert_allclose(loads.force_B, [-0.3 * qs, -2.0 * qs * 0.6, 2.0 * qs * 0.8],
                               rtol=1e-14)
    ell = 12.0 - 10.0
    fy, fz = loads.force_B[1], loads.force_B[2]
    np.testing.assert_allclose(loads.moment_B, [0.0, ell * fz, -ell * fy], rtol=1e-14)
    assert loads.alpha_total_rad == pytest.approx(math.atan2(50.0, 300.0), rel=1e-15)
    assert loads.alpha_pitch_rad == pytest.approx(math.atan2(-30.0, 300.0), rel=1e-15)
    assert loads.alpha_yaw_rad == pytest.approx(math.atan2(-40.0, 300.0), rel=1e-15)


def test_pitch_damping_is_C_mq_q_S_l_squared_over_2V_times_the_transverse_rate():
    """M_damping = C_mq q S l^2 / (2 V) (0, w_y, w_z), negative C_mq opposing the rate."""
    air = dyn.AirState(5.0e4, 0.5, 300.0, (0.0, 0.0, 0.0))
    loads = dyn.aerodynamic_loads((600.0, 0.0, 0.0), 600.0, air, _aero(pitch_damping=-50.0),
                                  10.0, (0.0, 0.0), (0.1, 0.01, -0.02))
    c = -50.0 * (0.5 * 0.5 * 600.0**2) * 3.0 * 30.0**2 / (2.0 * 600.0)
    np.testing.assert_allclose(loads.damping_moment_B, [0.0, c * 0.01, c * -0.02], rtol=1e-15)


def test_no_aerodynamic_loads_without_airspeed():
    """At 1 mm/s or less the flow has no direction: no loads."""
    air = dyn.AirState(5.0e4, 0.5, 300.0, (0.0, 0.0, 0.0))
    assert dyn.aerodynamic_loads((1e-3, 0.0, 0.0), 1e-3, air, _aero(), 10.0, (0.0, 0.0),
                                 (0.0, 0.0, 0.0)) is None
