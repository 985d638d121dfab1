"""Validation of lvnav.frames: the rotation rule, quaternions, angles, geodesy, the frame L.

These tests pin the conventions of the ``lvnav`` package docstring: ``v_A = R_AB @ v_B``, the
paper's R_x, R_y, R_z are passive, ``R_EI = R_z(S)``. Each test names its reference.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from lvnav import earth, frames

RNG_SEED = 20240611
DEG = math.pi / 180.0

# Vega's launch pad (ELV, Kourou), approximate, and a launch azimuth: a test site only.
KOUROU_LAT = 5.236 * DEG
KOUROU_LON = -52.775 * DEG
KOUROU_H = 20.0
KOUROU_AZ = 13.0 * DEG


def _random_quats(n, seed=RNG_SEED):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _assert_rotation(R, atol=1e-14):
    assert_allclose(R @ R.T, np.eye(3), atol=atol)
    assert_allclose(np.linalg.det(R), 1.0, atol=atol)


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


# --- Elementary rotations -----------------------------------------------------------------


def test_elementary_rotations_are_the_papers_printed_passive_matrices():
    a = 0.3
    c, s = math.cos(a), math.sin(a)
    assert_array_equal(frames.R_z(a), [[c, s, 0], [-s, c, 0], [0, 0, 1]])
    assert_array_equal(frames.R_x(a), [[1, 0, 0], [0, c, s], [0, -s, c]])
    assert_array_equal(frames.R_y(a), [[c, 0, -s], [0, 1, 0], [s, 0, c]])
    for R in (frames.R_x, frames.R_y, frames.R_z):
        _assert_rotation(R(a))
        assert_allclose(R(a).T, R(-a), atol=1e-16)


def test_r_ei_maps_i_coordinates_to_e_coordinates():
    # Greenwich (E's X axis) lies at angle S east of the equinox; in E it is (1, 0, 0).
    S = 1.1
    greenwich_I = np.array([math.cos(S), math.sin(S), 0.0])
    assert_allclose(frames.R_EI(S) @ greenwich_I, [1.0, 0.0, 0.0], atol=1e-16)
    assert_array_equal(frames.R_EI(S), frames.R_z(S))
    assert_array_equal(frames.R_IE(S), frames.R_z(S).T)


def test_r_ie_rate_is_the_earth_rotation_eastwards():
    # Kinematics d/dt R_IE = [w_IE_I x] R_IE with w_IE_I = (0, 0, +omega_E).
    S0, dt = 0.7, 1.0
    w = earth.OMEGA_E_RAD_S
    dR = (frames.R_IE(S0 + w * dt) - frames.R_IE(S0 - w * dt)) / (2.0 * dt)
    wx, wy, wz = frames.w_IE_I
    skew = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    assert_allclose(dR, skew @ frames.R_IE(S0), atol=1e-15)
    assert_array_equal(frames.w_IE_I, [0.0, 0.0, earth.OMEGA_E_RAD_S])


# --- Quaternions --------------------------------------------------------------------------


def test_quat_to_rotmat_is_orthonormal_for_random_unit_quaternions():
    for R in frames.quat_to_rotmat(_random_quats(50)):
        _assert_rotation(R)


def test_quat_to_rotmat_uses_the_corrected_element_3_2_of_the_papers_matrix():
    # DESIGN section 5: the paper prints C[3,2] = 2(l2 l3 - l0 l1); orthonormality needs +.
    q0, q1, q2, q3 = _random_quats(1)[0]
    R = frames.quat_to_rotmat([q0, q1, q2, q3])
    assert_allclose(R[2, 1], 2.0 * (q2 * q3 + q0 * q1), rtol=1e-15)
    printed = R.copy()
    printed[2, 1] = 2.0 * (q2 * q3 - q0 * q1)
    assert np.max(np.abs(printed @ printed.T - np.eye(3))) > 1e-3


@pytest.mark.parametrize(("axis", "R_axis"), [(0, frames.R_x), (1, frames.R_y), (2, frames.R_z)])
def test_axis_angle_quaternion_equals_transposed_passive_rotation(axis, R_axis):
    # q_AB turns B from A by +a about the axis; the paper's passive R_axis(a) is then R_BA.
    for a in (-2.5, -0.4, 0.0, 1e-9, 0.7, 3.0):
        e = np.zeros(3)
        e[axis] = 1.0
        q = frames.quat_from_axis_angle(e, a)
        assert_allclose(frames.quat_to_rotmat(q), R_axis(a).T, atol=1e-15)


def test_quaternion_of_a_composition_matches_the_product_of_passive_rotations():
    # R_LB = (R_x(c) R_y(b) R_z(a)).T = R_z(a).T R_y(b).T R_x(c).T = R(qz (x) qy (x) qx).
    a, b, c = 0.4, -0.9, 2.2
    q = frames.quat_multiply(
        frames.quat_multiply(
            frames.quat_from_axis_angle([0, 0, 1], a), frames.quat_from_axis_angle([0, 1, 0], b)
        ),
        frames.quat_from_axis_angle([1, 0, 0], c),
    )
    expected = (frames.R_x(c) @ frames.R_y(b) @ frames.R_z(a)).T
    assert_allclose(frames.quat_to_rotmat(q), expected, atol=1e-15)


def test_quat_multiply_composes_like_matrix_products():
    p, q = _random_quats(20), _random_quats(20, seed=RNG_SEED + 1)
    R_pq = frames.quat_to_rotmat(frames.quat_multiply(p, q))
    assert_allclose(R_pq, frames.quat_to_rotmat(p) @ frames.quat_to_rotmat(q), atol=1e-15)


def test_conjugate_is_the_inverse_and_normalize_gives_unit_norm():
    q = _random_quats(10)
    assert_allclose(
        frames.quat_multiply(q, frames.quat_conjugate(q)), [[1, 0, 0, 0]] * 10, atol=1e-15
    )
    assert_allclose(np.linalg.norm(frames.quat_normalize(3.0 * q), axis=1), 1.0, rtol=1e-15)
    assert_allclose(
        frames.quat_to_rotmat(frames.quat_conjugate(q[0])),
        frames.quat_to_rotmat(q[0]).T,
        atol=1e-15,
    )


def test_quat_rotate_equals_rotation_matrix_times_vector():
    q = _random_quats(20)
    v = np.random.default_rng(RNG_SEED).normal(size=(20, 3))
    expected = np.einsum("nij,nj->ni", frames.quat_to_rotmat(q), v)
    assert_allclose(frames.quat_rotate(q, v), expected, atol=1e-14)
    assert_allclose(frames.quat_rotate(q[0], v[0]), expected[0], atol=1e-14)


def test_rotmat_to_quat_round_trip_including_half_turns():
    q = _random_quats(50)
    q = q * np.where(q[:, :1] < 0, -1.0, 1.0)
    # Half turns about each axis and near them exercise every Shepperd pivot.
    extra = [
        frames.quat_from_axis_angle(ax, a) for ax in np.eye(3) for a in (math.pi, math.pi - 1e-7)
    ]
    extra.append(np.array([1.0, 0.0, 0.0, 0.0]))
    q = np.vstack([q, extra])
    q_back = frames.rotmat_to_quat(frames.quat_to_rotmat(q))
    assert np.all(q_back[:, 0] >= 0.0)
    assert_allclose(q_back, q, atol=1e-14)
    assert frames.rotmat_to_quat(np.eye(3)).shape == (4,)


def test_rotation_vector_quaternion_is_axis_angle_and_round_trips():
    rng = np.random.default_rng(RNG_SEED)
    axes = rng.normal(size=(6, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    for angle in (0.0, 1e-12, 1e-6, 9.9e-5, 1.01e-4, 0.3, 2.0, math.pi - 1e-6):
        phi = angle * axes
        q = frames.quat_from_rotation_vector(phi)
        expected = np.array([frames.quat_from_axis_angle(n, angle) for n in axes])
        assert_allclose(q, expected, atol=1e-16)
        assert_allclose(frames.rotation_vector_from_quat(q), phi, atol=1e-15 * max(angle, 1.0))
    assert_allclose(frames.quat_from_rotation_vector(np.zeros(3)), [1.0, 0.0, 0.0, 0.0])
    # -q is the same rotation: the rotation vector comes out the same.
    q = frames.quat_from_rotation_vector([0.1, -0.2, 0.3])
    assert_allclose(frames.rotation_vector_from_quat(-q), [0.1, -0.2, 0.3], atol=1e-15)


# --- Pitch, yaw, roll in L ----------------------------------------------------------------


def test_body_x_axis_in_l_is_the_stated_closed_form():
    for pitch, yaw, roll in [(0.3, -0.2, 1.0), (1.5, 0.7, -2.0), (-0.4, 0.0, 0.5)]:
        R_LB = frames.rotmat_from_pitch_yaw_roll(pitch, yaw, roll)
        _assert_rotation(R_LB)
        expected = [
            math.cos(yaw) * math.cos(pitch),
            math.cos(yaw) * math.sin(pitch),
            -math.sin(yaw),
        ]
        assert_allclose(R_LB @ [1.0, 0.0, 0.0], expected, atol=1e-15)


def test_pitch_90_deg_is_the_vehicle_standing_on_the_pad():
    R_LB = frames.rotmat_from_pitch_yaw_roll(90.0 * DEG, 0.0, 0.0)
    assert_allclose(R_LB @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)  # nose up (Y_L)
    assert_allclose(R_LB @ [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], atol=1e-15)  # Z_B = Z_L


def test_angles_round_trip_through_the_rotation_matrix_over_the_flight_envelope():
    pitches = np.array([-179.0, -30.0, -1e-3, 0.0, 1e-3, 30.0, 89.999, 90.0, 90.001, 135.0, 179.9])
    yaws = np.array([-89.0, -45.0, -1e-6, 0.0, 30.0, 89.0])
    rolls = np.array([-179.9, -90.0, 0.0, 1e-3, 45.0, 179.9])
    for pitch in pitches * DEG:
        for yaw in yaws * DEG:
            for roll in rolls * DEG:
                R = frames.rotmat_from_pitch_yaw_roll(pitch, yaw, roll)
                back = frames.pitch_yaw_roll_from_rotmat(R)
                assert_allclose(_wrap(np.subtract(back, (pitch, yaw, roll))), 0.0, atol=2e-12)


# --- Geodetic coordinates -----------------------------------------------------------------


def test_geodetic_round_trip_from_minus_10_km_to_40000_km_poles_and_equator_included():
    lat = np.linspace(-90.0, 90.0, 361) * DEG
    h = np.array([-10e3, 0.0, 500.0, 100e3, 1e6, 20e6, 40e6])
    lat_grid, h_grid = (a.ravel() for a in np.meshgrid(lat, h))
    lon_grid = np.linspace(-179.9, 180.0, lat_grid.size) * DEG
    p = frames.geodetic_to_ecef(lat_grid, lon_grid, h_grid)
    assert p.shape == (lat_grid.size, 3)
    lat_back, lon_back, h_back = frames.ecef_to_geodetic(p)
    assert_allclose(lat_back, lat_grid, rtol=0.0, atol=1e-12)
    assert_allclose(h_back, h_grid, rtol=0.0, atol=1e-6)
    off_pole = np.abs(lat_grid) < 89.999 * DEG
    assert_allclose(_wrap(lon_back - lon_grid)[off_pole], 0.0, atol=1e-12)


def test_poles_and_equator_are_exact():
    for h in (-10e3, 0.0, 40e6):
        lat, lon, h_back = frames.ecef_to_geodetic([0.0, 0.0, earth.B_M + h])
        assert (lat, lon) == (math.pi / 2, 0.0)
        assert_allclose(h_back, h, atol=1e-6)
        lat, _, h_back = frames.ecef_to_geodetic([0.0, 0.0, -(earth.B_M + h)])
        assert lat == -math.pi / 2
        assert_allclose(h_back, h, atol=1e-6)
        lat, lon, h_back = frames.ecef_to_geodetic([0.0, earth.A_M + h, 0.0])
        assert (lat, lon) == (0.0, math.pi / 2)
        assert_allclose(h_back, h, atol=1e-6)


def test_scalar_and_vector_geodetic_to_ecef_agree():
    p = frames.geodetic_to_ecef(0.4, -1.2, 350.0)
    assert p.shape == (3,)
    assert_allclose(frames.geodetic_to_ecef([0.4], [-1.2], [350.0])[0], p, rtol=1e-15)
    lat, lon, h = frames.ecef_to_geodetic(p)
    assert all(isinstance(v, float) for v in (lat, lon, h))
    lat_v, lon_v, h_v = frames.ecef_to_geodetic(p[np.newaxis])
    assert_allclose([lat_v[0], lon_v[0], h_v[0]], [lat, lon, h], rtol=1e-15)


def _dms(deg, minutes, seconds):
    return (deg + minutes / 60.0 + seconds / 3600.0) * DEG


@pytest.mark.parametrize(
    ("lat", "lon", "h", "xyz", "h_tol"),
    [
        # NGS datasheet, CORS P055 (GLENDIVEWTMT2006 ARP, PID DI2263), NAD 83(2011).
        (
            _dms(47, 7, 0.14491),
            -_dms(104, 41, 6.39476),
            668.450,
            (-1102409.924, -4206590.343, 4651093.534),
            1e-3,
        ),
        # NGS datasheet, CORS MHCB (MT HAMILTON BARD ARP, PID AF9702), NAD 83(CORS); h to 1 cm.
        (
            _dms(37, 20, 29.50149),
            -_dms(121, 38, 33.22769),
            1262.36,
            (-2664063.021, -4323173.285, 3848361.451),
            1e-2,
        ),
    ],
)
def test_geodetic_conversion_matches_ngs_published_station_coordinates(lat, lon, h, xyz, h_tol):
    # NAD 83 uses GRS 80, whose flattening differs from WGS-84's by 1.6e-11 (< 0.1 mm here);
    # the datasheets round XYZ to 1 mm and latitude/longitude to 1e-5 arcsec (0.3 mm).
    assert_allclose(frames.geodetic_to_ecef(lat, lon, h), xyz, rtol=0.0, atol=1e-3 + h_tol)
    lat_back, lon_back, h_back = frames.ecef_to_geodetic(np.array(xyz))
    assert_allclose([lat_back, lon_back], [lat, lon], rtol=0.0, atol=1.5e-10)
    assert_allclose(h_back, h, atol=1e-3 + h_tol)


# --- Local frames and the launch frame ----------------------------------------------------


def _enu_axes_in_e(lat, lon):
    """East, north, up (geodetic normal) unit vectors in E, written out."""
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.array(
        [-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)]
    )
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    return east, north, up


def test_enu_and_ned_columns_are_east_north_up_and_up_is_the_ellipsoid_normal():
    lat, lon = 38.0 * DEG, 56.0 * DEG
    east, north, up = _enu_axes_in_e(lat, lon)
    assert_allclose(frames.R_EN_enu(lat, lon), np.column_stack([east, north, up]), atol=1e-15)
    assert_allclose(frames.R_EN_ned(lat, lon), np.column_stack([north, east, -up]), atol=1e-15)
    # Reference: the gradient of x^2/a^2 + y^2/a^2 + z^2/b^2 at the surface point is the normal.
    x, y, z = frames.geodetic_to_ecef(lat, lon, 0.0)
    normal = np.array([x / earth.A_M**2, y / earth.A_M**2, z / earth.B_M**2])
    assert_allclose(up, normal / np.linalg.norm(normal), atol=1e-15)


@pytest.mark.parametrize("az_deg", [0.0, 13.0, 90.0, 108.0, 200.0, -45.0])
def test_launch_frame_axes_in_enu_are_azimuth_up_and_their_cross_product(az_deg):
    lat, lon, az = KOUROU_LAT, KOUROU_LON, az_deg * DEG
    R_NL = frames.R_EN_enu(lat, lon).T @ frames.R_EL(lat, lon, az)
    _assert_rotation(R_NL)
    assert_allclose(R_NL[:, 0], [math.sin(az), math.cos(az), 0.0], atol=1e-15)
    assert_allclose(R_NL[:, 1], [0.0, 0.0, 1.0], atol=1e-15)
    assert_allclose(R_NL[:, 2], [math.cos(az), -math.sin(az), 0.0], atol=1e-15)
    assert_allclose(np.cross(R_NL[:, 0], R_NL[:, 1]), R_NL[:, 2], atol=1e-15)


def test_papers_printed_a_puts_incs_x_108_deg_west_of_north():
    # DESIGN section 5: A^T = R_y(-90 + Az) R_x(phi) R_z(lam - 90) at Az = 108, phi = 38,
    # lam = 56 deg gives X at azimuth -108 deg (252 deg) and Y along the up of latitude phi.
    Az, phi, lam = 108.0 * DEG, 38.0 * DEG, 56.0 * DEG
    A = frames.A_paper(Az, phi, lam)
    _assert_rotation(A)
    x_enu = frames.R_EN_enu(phi, lam).T @ A[:, 0]
    assert_allclose(x_enu[2], 0.0, atol=1e-15)
    azimuth_deg = math.degrees(math.atan2(x_enu[0], x_enu[1])) % 360.0
    assert_allclose(azimuth_deg, 360.0 - 108.0, atol=1e-12)
    # Y is the direction of latitude phi seen from the centre (geocentric, as printed).
    up_phi = [math.cos(phi) * math.cos(lam), math.cos(phi) * math.sin(lam), math.sin(phi)]
    assert_allclose(A[:, 1], up_phi, atol=1e-15)


def test_conventional_launch_frame_is_the_printed_a_with_azimuth_negated():
    for lat, lon, az in [(38.0, 56.0, 108.0), (5.236, -52.775, 13.0), (-30.0, 170.0, 250.0)]:
        lat, lon, az = lat * DEG, lon * DEG, az * DEG
        assert_allclose(
            frames.R_EL(lat, lon, az), frames.A_paper(-az, lat, lon), rtol=0.0, atol=1e-15
        )


def _kourou_frame(S0=1.234):
    return frames.LaunchFrame.from_site(KOUROU_LAT, KOUROU_LON, KOUROU_H, KOUROU_AZ, S0)


def test_launch_frame_rotation_is_proper_and_its_axes_follow_azimuth_and_up():
    L = _kourou_frame()
    _assert_rotation(L.R_IL)
    R_NL = frames.R_EN_enu(L.lat_rad, L.lon_rad).T @ frames.R_EI(L.S0_rad) @ L.R_IL
    assert_allclose(R_NL[:, 0], [math.sin(KOUROU_AZ), math.cos(KOUROU_AZ), 0.0], atol=1e-15)
    assert_allclose(R_NL[:, 1], [0.0, 0.0, 1.0], atol=1e-15)
    assert not L.R_IL.flags.writeable


def test_pad_at_lift_off_is_the_origin_of_l_and_its_geodetic_position():
    L = _kourou_frame()
    assert_allclose(L.p_L_from_I(L.p_IL_I), 0.0, atol=1e-9)
    assert_allclose(
        L.p_E_from_I(L.p_IL_I, 0.0),
        frames.geodetic_to_ecef(KOUROU_LAT, KOUROU_LON, KOUROU_H),
        atol=1e-8,
    )
    lat, lon, h = L.geodetic_from_I(L.p_IL_I, 0.0)
    assert_allclose([lat, lon], [KOUROU_LAT, KOUROU_LON], atol=1e-14)
    assert_allclose(h, KOUROU_H, atol=1e-8)


def test_earth_fixed_pad_moves_in_l_as_omega_cross_r_predicts():
    L = _kourou_frame()
    w = earth.OMEGA_E_RAD_S

    def pad_L(t):
        return L.p_L_from_I(L.p_I_from_E(L.p_EL_E, t))

    # Velocity at lift-off: R_LI (w_IE x p_IL) = w rho (sin Az, 0, cos Az), eastwards.
    rho = math.hypot(L.p_EL_E[0], L.p_EL_E[1])
    v_L = (pad_L(1.0) - pad_L(-1.0)) / 2.0
    assert_allclose(
        v_L, w * rho * np.array([math.sin(KOUROU_AZ), 0.0, math.cos(KOUROU_AZ)]), atol=1e-7
    )
    assert_allclose(L.v_L_from_I(np.cross(frames.w_IE_I, L.p_IL_I)), v_L, atol=1e-7)
    # After 600 s: the pad has turned by w t about Z in I (closed-form rotation).
    t = 600.0
    q_turn = frames.quat_from_axis_angle([0.0, 0.0, 1.0], w * t)
    expected = L.R_IL.T @ (frames.quat_rotate(q_turn, L.p_IL_I) - L.p_IL_I)
    assert_allclose(pad_L(t), expected, atol=1e-8)
    # It stays at its geodetic position, and its ground-relative velocity is zero.
    lat, lon, h = L.geodetic_from_I(L.p_I_from_E(L.p_EL_E, t), t)
    assert_allclose([lat, lon, h], [KOUROU_LAT, KOUROU_LON, KOUROU_H], atol=1e-8)
    p_I = L.p_I_from_E(L.p_EL_E, t)
    assert_allclose(L.v_E_from_I(p_I, np.cross(frames.w_IE_I, p_I), t), 0.0, atol=1e-9)


def test_launch_frame_conversions_round_trip_and_vectorize():
    L = _kourou_frame()
    rng = np.random.default_rng(RNG_SEED)
    p_L = rng.normal(size=(5, 3)) * 1e5
    v_L = rng.normal(size=(5, 3)) * 1e3
    t = np.linspace(0.0, 500.0, 5)
    p_I = L.p_I_from_L(p_L)
    assert_allclose(L.p_L_from_I(p_I), p_L, atol=1e-8)
    assert_allclose(L.v_L_from_I(L.v_I_from_L(v_L)), v_L, atol=1e-12)
    p_E = L.p_E_from_I(p_I, t)
    for k in range(5):
        assert_allclose(p_E[k], L.R_EI(t[k]) @ p_I[k], atol=1e-8)
        assert_allclose(L.p_E_from_I(p_I[k], t[k]), p_E[k], atol=1e-8)
    assert_allclose(L.p_I_from_E(p_E, t), p_I, atol=1e-8)
    lat, lon, h = L.geodetic_from_I(p_I, t)
    assert lat.shape == lon.shape == h.shape == (5,)
    # Ground velocity by differentiating p_E(t) of a moving point.
    v_I = L.v_I_from_L(v_L[0])
    dt = 1e-2
    p_E_plus = L.p_E_from_I(p_I[0] + v_I * dt, t[0] + dt)
    p_E_minus = L.p_E_from_I(p_I[0] - v_I * dt, t[0] - dt)
    assert_allclose(L.v_E_from_I(p_I[0], v_I, t[0]), (p_E_plus - p_E_minus) / (2 * dt), atol=1e-6)
    assert_allclose(L.R_EI(0.0), frames.R_EI(L.S0_rad), atol=0.0)


def test_float_rotation_vector_kernel_equals_the_array_form():
    """Reference: quat_from_rotation_vector (exact cos/sin form); the float kernel of the hot
    paths gives the same quaternion below and above its series threshold (1e-4 rad)."""
    from lvnav.frames import quat_from_rotation_vector, quat_from_rotation_vector_xyz

    for phi in ([1e-7, -2e-7, 3e-8], [3e-5, 5e-5, -4e-5], [0.3, -1.2, 2.0], [0.0, 0.0, 0.0]):
        np.testing.assert_allclose(quat_from_rotation_vector_xyz(*phi),
                                   quat_from_rotation_vector(np.array(phi)), rtol=0, atol=1e-16)
