"""The gyro-stabilized platform: the grade, the error model term by term against closed forms,
and the GyroStabilizedPlatform system (ports, the first sample, the float kernel against the
numpy reference, the drift through time, reproducibility).

References (each test names its own): the paper's chain dW_ONCS = R_a D_GSP R_HB dW_INCS,
dW_ACC_i = (dW_ONCS_i + dW_i) S_i and the dead band; R_HB = R_x(dH) R_y(dA) R_z(dV) with the
paper's passive R_x, R_y, R_z (the lvnav deviation: azimuth about the vertical Y_L); the drift
eps_{i+1} = eps_i + omega dt with the three-term omega of lvnav.sensors.platform (deviation 3);
D_GSP = E + M(eps) as the first-order form of the passive rotation by eps; the normal
distribution's sampling error of a standard deviation, sigma / sqrt(2 n).
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from lvnav import messages as msg
from lvnav.frames import (
    LaunchFrame,
    R_x,
    R_y,
    R_z,
    pitch_yaw_roll_from_rotmat,
    quat_from_rotation_vector,
    quat_multiply,
    quat_to_rotmat,
    rotmat_from_pitch_yaw_roll,
    rotmat_to_quat,
)
from lvnav.models.grades import PlatformGrade
from lvnav.sensors.platform import (
    N_ERROR_NORMALS,
    NOISE_BLOCK_SAMPLES,
    PLATFORM_STATE,
    GyroStabilizedPlatform,
    PlatformErrors,
    accelerometer_reading,
    alignment_matrix,
    draw_platform_errors,
    drift_matrix_first_order,
    drift_rate,
    drift_rotation,
    gimbal_angles,
    platform_R_PL,
    platform_sample,
)

G0 = 9.80665
DEG_H = math.pi / 648000.0  # rad/s
ARCSEC = math.pi / 648000.0  # rad
DT = 0.02  # s: the platform's 50 Hz
T0 = -0.5  # s: a start before lift-off
KOUROU = (math.radians(5.236), math.radians(-52.775), 0.0, math.radians(20.0), 1.3)
FRAME = LaunchFrame.from_site(*KOUROU)
R_LI = FRAME.R_IL.T
Z6 = np.zeros(6)


def _errors(grade, seed=0) -> PlatformErrors:
    return draw_platform_errors(grade, np.random.default_rng(seed))


# -- the grade -------------------------------------------------------------------------------


def test_grade_defaults_si_and_validation():
    """Reference: the documented [EST] defaults and the unit definitions; the YAML loader fills
    the dataclass (vectors as lists); sigmas must be >= 0 and vectors 3 numbers."""
    g = PlatformGrade()
    assert (g.alignment_azimuth_sigma_arcsec, g.alignment_horizon_sigma_arcsec,
            g.alignment_vertical_sigma_arcsec) == (120.0, 60.0, 60.0)
    assert g.free_drift_expected_deg_h == [0.3, -0.2, 0.25] and g.free_drift_sigma_deg_h == 1.0
    assert g.acceleration_drift_expected_deg_h_per_g == [0.5, 0.5, 0.5]
    assert g.unbalance_drift_expected_deg_h_per_g == [1.0, 1.0, 1.0]
    assert g.rigidity_drift_expected_deg_h_per_g2 == [0.0, 0.0, 0.0]
    assert (g.acceleration_drift_sigma_deg_h_per_g, g.unbalance_drift_sigma_deg_h_per_g,
            g.rigidity_drift_sigma_deg_h_per_g2) == (1.0, 2.5, 0.1)
    assert (g.accelerometer_misalignment_sigma_arcsec, g.accelerometer_scale_factor_ppm,
            g.accelerometer_bias_ug, g.accelerometer_vrw_m_s_per_sqrt_h, g.deadband_m_s,
            g.gimbal_angle_bias_sigma_arcsec, g.gimbal_angle_noise_arcsec) == (
        60.0, 300.0, 100.0, 0.01, 1e-5, 20.0, 10.0)
    assert g.alignment_azimuth_sigma_si == pytest.approx(120.0 * ARCSEC, rel=1e-14)
    assert g.free_drift_expected_si == pytest.approx([0.3 * DEG_H, -0.2 * DEG_H, 0.25 * DEG_H])
    assert g.rigidity_drift_sigma_si == pytest.approx(0.1 * DEG_H)
    assert g.accelerometer_bias_si == pytest.approx(100e-6 * G0)
    assert g.accelerometer_vrw_si == pytest.approx(0.01 / 60.0)
    assert g.accelerometer_scale_factor_si == pytest.approx(3e-4)
    assert g.gimbal_angle_noise_si == pytest.approx(10.0 * ARCSEC)
    # a default list is not shared between instances
    g.free_drift_expected_deg_h[0] = 9.0
    assert PlatformGrade().free_drift_expected_deg_h[0] == 0.3

    off = PlatformGrade.errors_off()
    for f in dataclasses.fields(off):
        value = getattr(off, f.name)
        assert value == [0.0, 0.0, 0.0] or value == 0.0, f.name
    one = PlatformGrade.only(deadband_m_s=1e-4, free_drift_expected_deg_h=[1.0, 2.0, 3.0])
    assert one.deadband_m_s == 1e-4 and one.free_drift_expected_deg_h == [1.0, 2.0, 3.0]
    assert one.alignment_azimuth_sigma_arcsec == 0.0

    loaded = yaml_load_typed(schema=PlatformGrade, data=(
        "unbalance_drift_expected_deg_h_per_g: [0.5, -0.5, 1]\ndeadband_m_s: 2.0e-5\n"))
    assert loaded.unbalance_drift_expected_deg_h_per_g == [0.5, -0.5, 1.0]
    assert loaded.deadband_m_s == 2e-5 and loaded.accelerometer_bias_ug == 100.0

    with pytest.raises(ValueError, match="free_drift_sigma_deg_h"):
        PlatformGrade(free_drift_sigma_deg_h=-0.1)
    with pytest.raises(ValueError, match="deadband_m_s"):
        PlatformGrade(deadband_m_s=float("nan"))
    with pytest.raises(ValueError, match="free_drift_expected_deg_h"):
        PlatformGrade(free_drift_expected_deg_h=[0.1, 0.2])
    with pytest.raises(ValueError, match="rigidity_drift_expected_deg_h_per_g2"):
        PlatformGrade(rigidity_drift_expected_deg_h_per_g2=[0.0, float("inf"), 0.0])


# -- the attitude of the platform ------------------------------------------------------------


def test_first_order_drift_matrix_is_the_exact_rotation_to_first_order():
    """Reference: the passive rotation by eps is E - [eps]x + [eps]x^2 / 2 + ..., and the paper's
    M(eps) = -[eps]x: their difference is second order (at most |eps|^2, shrinking 100-fold
    when eps shrinks 10-fold); the platform's X axis turns towards +Y for eps about +Z."""
    u = np.array([0.3, -0.8, 0.52])
    u /= np.linalg.norm(u)
    ratios = []
    for s in (1e-2, 1e-3):
        eps = s * u
        exact = drift_rotation(eps)
        np.testing.assert_allclose(exact @ exact.T, np.eye(3), atol=1e-15)
        diff = np.max(np.abs(exact - drift_matrix_first_order(eps)))
        assert 0.05 * s * s < diff < s * s
        ratios.append(diff)
    assert ratios[0] / ratios[1] == pytest.approx(100.0, rel=0.01)
    x_P_in_P0 = drift_rotation([0.0, 0.0, 1e-3]).T @ [1.0, 0.0, 0.0]
    np.testing.assert_allclose(x_P_in_P0, [1.0, 1e-3, 0.0], atol=1e-6)


def test_alignment_angles_act_about_the_documented_axes():
    """Reference: R_HB = R_x(dH) R_y(dA) R_z(dV) (passive): dA turns about the vertical Y_L (a
    vertical increment unchanged, a downrange one gets a Z_P part), dH about X_L, dV about Z_L
    (a vertical increment leans into X_P); each drawn alone, the accelerometers read R_HB dW."""
    a = 1e-3
    up, downrange = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(alignment_matrix(a, 0.0, 0.0) @ up, up, atol=1e-16)
    np.testing.assert_allclose(alignment_matrix(a, 0.0, 0.0) @ downrange,
                               [math.cos(a), 0.0, math.sin(a)], atol=1e-16)
    np.testing.assert_allclose(alignment_matrix(0.0, a, 0.0) @ up,
                               [0.0, math.cos(a), -math.sin(a)], atol=1e-16)
    np.testing.assert_allclose(alignment_matrix(0.0, a, 0.0) @ downrange, downrange, atol=1e-16)
    np.testing.assert_allclose(alignment_matrix(0.0, 0.0, a) @ up,
                               [math.sin(a), math.cos(a), 0.0], atol=1e-16)
    np.testing.assert_allclose(alignment_matrix(0.1, 0.2, 0.3),
                               R_x(0.2) @ R_y(0.1) @ R_z(0.3), atol=1e-16)

    dW_L = np.array([0.4, 2.0, -0.1])
    for k, field in enumerate(("alignment_azimuth_sigma_arcsec", "alignment_horizon_sigma_arcsec",
                               "alignment_vertical_sigma_arcsec")):
        e = _errors(PlatformGrade.only(**{field: 60.0}), seed=k)
        angles = np.zeros(3)
        angles[k] = e.alignment_rad[k]
        np.testing.assert_array_equal(e.alignment_rad, angles)
        assert 1e-6 < abs(angles[k]) < 1e-3
        reading, _, eps = platform_sample(e, np.zeros(3), dW_L, np.eye(3), DT, Z6)
        np.testing.assert_allclose(reading, alignment_matrix(*angles) @ dW_L, rtol=0, atol=1e-16)
        np.testing.assert_array_equal(eps, np.zeros(3))


# -- the drift -------------------------------------------------------------------------------


def test_free_drift_gives_eps_free_t():
    """Reference: with only the free drift, omega = eps_CB whatever the acceleration, so after
    n samples eps = eps_CB n dt (expected plus the drawn random part)."""
    e = _errors(PlatformGrade.only(free_drift_expected_deg_h=[0.3, -0.2, 0.25],
                                   free_drift_sigma_deg_h=0.1))
    assert np.all(e.free_drift != np.array([0.3, -0.2, 0.25]) * DEG_H)
    eps = np.zeros(3)
    n = 500
    for k in range(n):
        dW_L = np.array([30.0 * math.sin(0.01 * k), 0.5, -0.2]) * DT
        _, _, eps = platform_sample(e, eps, dW_L, np.eye(3), DT, Z6)
    np.testing.assert_allclose(eps, e.free_drift * n * DT, rtol=1e-12)


def _only(**coefficients):
    zero = np.zeros(3)
    args = dict(free=zero, acceleration=zero, unbalance=zero, rigidity=zero)
    args.update(coefficients)
    return args


def test_acceleration_drift_is_proportional_to_the_acceleration_along_the_axis():
    """Reference: omega_i = eps_iy a_i / g0: each axis' drift follows its own acceleration."""
    c = np.array([0.2, 0.3, 0.4]) * DEG_H
    for i in range(3):
        for scale in (1.0, -2.5):
            a = np.zeros(3)
            a[i] = scale * G0
            expected = np.zeros(3)
            expected[i] = scale * c[i]
            np.testing.assert_allclose(drift_rate(a, **_only(acceleration=c)), expected,
                                       rtol=1e-15, atol=0)


def test_unbalance_couples_the_documented_axes():
    """Reference: omega_i = eps_ik a_k / g0 with k(x, y, z) = (z, x, y): an acceleration along Z
    drifts the X axis, along X the Y axis, along Y the Z axis."""
    u = np.array([0.1, 0.2, 0.3]) * DEG_H
    for k_axis, drifting in ((2, 0), (0, 1), (1, 2)):
        a = np.zeros(3)
        a[k_axis] = 3.0 * G0
        expected = np.zeros(3)
        expected[drifting] = 3.0 * u[drifting]
        np.testing.assert_allclose(drift_rate(a, **_only(unbalance=u)), expected, rtol=1e-15,
                                   atol=0)


def test_rigidity_drift_is_quadratic():
    """Reference: omega_i = eps_iHP a_i a_k / g0^2: zero with one component alone, four times
    larger when the acceleration doubles."""
    r = np.array([0.02, 0.03, 0.05]) * DEG_H
    for i in range(3):
        a = np.zeros(3)
        a[i] = 5.0 * G0
        np.testing.assert_array_equal(drift_rate(a, **_only(rigidity=r)), np.zeros(3))
    a = np.array([1.0, -2.0, 3.0]) * G0
    expected = r * np.array([1.0 * 3.0, -2.0 * 1.0, 3.0 * -2.0])
    np.testing.assert_allclose(drift_rate(a, **_only(rigidity=r)), expected, rtol=1e-15)
    np.testing.assert_allclose(drift_rate(2.0 * a, **_only(rigidity=r)), 4.0 * expected,
                               rtol=1e-15)


def test_acceleration_drift_accumulates_through_samples():
    """Reference: a constant specific force f along the vertical Y: eps_y = eps_yy (f / g0) t,
    eps_z = eps_zk (f / g0) t (unbalance of Z couples to Y), eps_x = 0, to first order."""
    grade = PlatformGrade.only(acceleration_drift_expected_deg_h_per_g=[0.5, 0.7, 0.9],
                               unbalance_drift_expected_deg_h_per_g=[0.2, 0.4, 0.6])
    e = _errors(grade)
    f = 3.0 * G0
    eps = np.zeros(3)
    n = 200
    for _ in range(n):
        _, _, eps = platform_sample(e, eps, np.array([0.0, f * DT, 0.0]), np.eye(3), DT, Z6)
    t = n * DT
    # the platform turns by eps, so the force picks up a part along X_P of order |eps| f:
    # the closed form holds to the relative order |eps| (4e-5 here)
    np.testing.assert_allclose(eps, [0.0, 0.7 * DEG_H * 3.0 * t, 0.6 * DEG_H * 3.0 * t],
                               rtol=1e-4, atol=1e-9)


# -- the accelerometers ----------------------------------------------------------------------


def test_accelerometer_misalignment_couples_axes():
    """Reference: R_a = R_x(dX) R_y(dY) R_z(dZ) = E - [d]x + O(d^2): an increment v along Y_P
    reads (dZ, 1, -dX) v to first order."""
    e = _errors(PlatformGrade.only(accelerometer_misalignment_sigma_arcsec=20.0), seed=3)
    dX, dY, dZ = e.accelerometer_misalignment_rad
    assert min(abs(dX), abs(dY), abs(dZ)) > 1e-7
    np.testing.assert_allclose(e.R_a, R_x(dX) @ R_y(dY) @ R_z(dZ), atol=1e-17)
    v = 2.0
    reading = accelerometer_reading([0.0, v, 0.0], DT, e, np.zeros(3))
    np.testing.assert_allclose(reading, e.R_a @ [0.0, v, 0.0], rtol=0, atol=1e-16)
    d2 = float(np.sum(e.accelerometer_misalignment_rad**2))
    np.testing.assert_allclose(reading, [dZ * v, v, -dX * v], rtol=0, atol=v * d2)


def test_scale_factor_scales_each_axis():
    """Reference: dW_ACC_i = dW_i S_i, S_i = 1 + N(0, 100 ppm)."""
    e = _errors(PlatformGrade.only(accelerometer_scale_factor_ppm=100.0), seed=4)
    assert np.all(np.abs(e.scale - 1.0) > 1e-7) and np.all(np.abs(e.scale - 1.0) < 1e-3)
    dW = np.array([3.0, -1.0, 0.2])
    np.testing.assert_array_equal(accelerometer_reading(dW, DT, e, np.zeros(3)), dW * e.scale)


def test_bias_gives_b_dt():
    """Reference: with only the bias, a zero increment reads b dt (and b dt + dW otherwise)."""
    e = _errors(PlatformGrade.only(accelerometer_bias_ug=50.0), seed=5)
    b = e.accelerometer_bias
    assert np.all(np.abs(b) > 1e-8) and np.all(np.abs(b) < 5.0 * 50e-6 * G0)
    np.testing.assert_allclose(accelerometer_reading(np.zeros(3), DT, e, np.zeros(3)), b * DT,
                               rtol=1e-15)
    np.testing.assert_allclose(accelerometer_reading([1.0, 2.0, 3.0], 0.01, e, np.zeros(3)),
                               np.array([1.0, 2.0, 3.0]) + b * 0.01, rtol=1e-15)


def test_vrw_noise_has_sigma_vrw_sqrt_dt():
    """Reference: the white part of dW has standard deviation vrw sqrt(dt) per sample, zero mean:
    20000 samples give it within 3 % (the sampling error is 0.5 %), the mean within 4 sigma /
    sqrt(n), and the three axes uncorrelated (|r| < 0.04)."""
    grade = PlatformGrade.only(accelerometer_vrw_m_s_per_sqrt_h=0.01)
    e = _errors(grade)
    rng = np.random.default_rng(11)
    n = 20000
    readings = np.array([accelerometer_reading(np.zeros(3), DT, e, rng.standard_normal(3))
                         for _ in range(n)])
    sigma = 0.01 / 60.0 * math.sqrt(DT)
    np.testing.assert_allclose(readings.std(axis=0) / sigma, 1.0, atol=0.03)
    assert np.all(np.abs(readings.mean(axis=0)) < 4.0 * sigma / math.sqrt(n))
    r = np.corrcoef(readings.T)
    assert np.all(np.abs(r[~np.eye(3, dtype=bool)]) < 0.04)


def test_dead_band_zeroes_small_increments_and_passes_larger_ones():
    """Reference: |dW_ACC_i| < threshold reads 0, the others pass unchanged (either sign)."""
    e = _errors(PlatformGrade.only(deadband_m_s=1e-4))
    reading = accelerometer_reading([5e-5, -9.9e-5, 2e-4], DT, e, np.zeros(3))
    np.testing.assert_array_equal(reading, [0.0, 0.0, 2e-4])
    reading = accelerometer_reading([-1.5e-4, 1e-4, 0.0], DT, e, np.zeros(3))
    np.testing.assert_array_equal(reading, [-1.5e-4, 1e-4, 0.0])
    # the threshold applies after the gain: 0.99e-4 m/s times a gain of 1.02 passes
    e2 = dataclasses.replace(e, scale=np.array([1.02, 1.0, 0.98]))
    np.testing.assert_array_equal(accelerometer_reading([0.99e-4, 0.99e-4, 1.01e-4], DT, e2,
                                                        np.zeros(3)),
                                  [0.99e-4 * 1.02, 0.0, 0.0])


# -- the gimbal angles -----------------------------------------------------------------------


def test_gimbal_angles_are_the_attitude_relative_to_the_platform():
    """Reference: error-free, the angles are those of R_PB = R_PL R_LB (those of R_LB for an
    ideal platform); the bias adds to them, the noise has its sigma."""
    R_LB = rotmat_from_pitch_yaw_roll(1.2, -0.3, 0.4)
    e = _errors(PlatformGrade.errors_off())
    _, angles, _ = platform_sample(e, np.zeros(3), np.zeros(3), R_LB, DT, Z6)
    np.testing.assert_allclose(angles, [1.2, -0.3, 0.4], atol=1e-15)
    R_PL = platform_R_PL(alignment_matrix(1e-3, -2e-3, 5e-4), [1e-3, 2e-3, -3e-3])
    np.testing.assert_allclose(gimbal_angles(R_PL, R_LB, np.zeros(3), np.zeros(3)),
                               pitch_yaw_roll_from_rotmat(R_PL @ R_LB), atol=1e-15)
    assert np.max(np.abs(np.array(pitch_yaw_roll_from_rotmat(R_PL @ R_LB))
                         - [1.2, -0.3, 0.4])) > 1e-3

    e = _errors(PlatformGrade.only(gimbal_angle_bias_sigma_arcsec=20.0), seed=2)
    assert np.all(np.abs(e.gimbal_bias) > 1e-7)
    _, angles, _ = platform_sample(e, np.zeros(3), np.zeros(3), R_LB, DT, Z6)
    np.testing.assert_allclose(angles, np.array([1.2, -0.3, 0.4]) + e.gimbal_bias, atol=1e-15)

    e = _errors(PlatformGrade.only(gimbal_angle_noise_arcsec=10.0))
    rng = np.random.default_rng(3)
    n = 5000
    samples = np.array([platform_sample(e, np.zeros(3), np.zeros(3), R_LB, DT,
                                        rng.standard_normal(6))[1] for _ in range(n)])
    np.testing.assert_allclose((samples - [1.2, -0.3, 0.4]).std(axis=0) / (10.0 * ARCSEC), 1.0,
                               atol=0.05)


# -- the draws -------------------------------------------------------------------------------


def test_draws_have_the_grade_sigmas_and_expectations():
    """Reference: each drawn term is normal with the grade's expectation (zero unless stated)
    and sigma: 3000 runs give the standard deviations within 10 % (sampling error 1.3 %) and the
    means within 4 sigma / sqrt(n)."""
    grade = PlatformGrade()
    rng = np.random.default_rng(7)
    n = 3000
    draws = [draw_platform_errors(grade, rng) for _ in range(n)]

    def check(values, mean, sigma):
        values = np.asarray(values)
        assert np.all(np.abs(values.std(axis=0) / sigma - 1.0) < 0.10)
        assert np.all(np.abs(values.mean(axis=0) - mean) < 4.0 * sigma / math.sqrt(n))

    check([d.alignment_rad for d in draws], 0.0,
          np.array([grade.alignment_azimuth_sigma_arcsec, grade.alignment_horizon_sigma_arcsec,
                    grade.alignment_vertical_sigma_arcsec]) * ARCSEC)
    check([d.free_drift for d in draws], np.array(grade.free_drift_expected_si),
          grade.free_drift_sigma_si)
    check([d.acceleration_drift for d in draws], np.array(grade.acceleration_drift_expected_si),
          grade.acceleration_drift_sigma_si)
    check([d.unbalance_drift for d in draws], np.array(grade.unbalance_drift_expected_si),
          grade.unbalance_drift_sigma_si)
    check([d.rigidity_drift for d in draws], 0.0, grade.rigidity_drift_sigma_si)
    check([d.accelerometer_misalignment_rad for d in draws], 0.0,
          grade.accelerometer_misalignment_sigma_arcsec * ARCSEC)
    check([d.scale for d in draws], 1.0, grade.accelerometer_scale_factor_ppm * 1e-6)
    check([d.accelerometer_bias for d in draws], 0.0, grade.accelerometer_bias_ug * 1e-6 * G0)
    check([d.gimbal_bias for d in draws], 0.0, grade.gimbal_angle_bias_sigma_arcsec * ARCSEC)
    d = draws[0]
    assert d.vrw == pytest.approx(grade.accelerometer_vrw_m_s_per_sqrt_h / 60.0)
    assert d.deadband == grade.deadband_m_s
    assert d.gimbal_noise == pytest.approx(grade.gimbal_angle_noise_arcsec * ARCSEC)
    np.testing.assert_allclose(d.R_HB, alignment_matrix(*d.alignment_rad), atol=1e-17)


def test_switching_one_term_off_keeps_the_others_draws():
    """Reference: the 27 normals are drawn in a fixed order whatever the grade."""
    grade = PlatformGrade()
    full = _errors(grade, seed=9)
    for change, changed in (({"free_drift_sigma_deg_h": 0.0}, {"free_drift"}),
                            ({"alignment_azimuth_sigma_arcsec": 0.0}, {"alignment_rad", "R_HB"}),
                            ({"accelerometer_bias_ug": 0.0}, {"accelerometer_bias"})):
        other = _errors(dataclasses.replace(grade, **change), seed=9)
        for f in dataclasses.fields(PlatformErrors):
            same = np.array_equal(getattr(full, f.name), getattr(other, f.name))
            assert same == (f.name not in changed), (change, f.name)
    off = _errors(PlatformGrade.errors_off(), seed=9)
    assert np.array_equal(off.R_a, np.eye(3)) and np.array_equal(off.scale, np.ones(3))
    rng = np.random.default_rng(9)
    draw_platform_errors(grade, rng)
    stream = np.random.default_rng(9).standard_normal(N_ERROR_NORMALS + 1)
    assert rng.standard_normal() == stream[-1]  # exactly 27 normals were drawn


# -- the system ------------------------------------------------------------------------------

F_I = np.array([12.0, -25.0, 31.0])  # m/s^2: a constant specific force in I
W_B = np.array([0.05, -0.2, 0.1])  # rad/s: a constant body rate
Q0_IB = rotmat_to_quat(FRAME.R_IL @ rotmat_from_pitch_yaw_roll(1.3, 0.1, -0.2))
W0_I = np.array([100.0, 20.0, -30.0])  # the plant's W_I at T0 (not zero: the latch matters)


def _W_I(t):
    return W0_I + F_I * (t - T0)


def _q_IB(t):
    return quat_multiply(Q0_IB, quat_from_rotation_vector(W_B * (t - T0)))


class Motion(LeafSystem):
    """sensed_integrals and truth_state of the known motion: constant f_I, constant w_B."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("sensed_integrals", BasicVector(msg.SENSED_INTEGRALS.size),
                                     self._integrals)
        self.DeclareVectorOutputPort("truth_state", BasicVector(msg.TRUTH_STATE.size),
                                     self._truth)

    def _integrals(self, context, out):
        u = np.zeros(msg.SENSED_INTEGRALS.size)
        u[msg.SENSED_INTEGRALS.W_I] = _W_I(context.get_time())
        out.SetFromVector(u)

    def _truth(self, context, out):
        x = np.zeros(msg.TRUTH_STATE.size)
        x[msg.TRUTH_STATE.q_IB] = _q_IB(context.get_time())
        x[msg.TRUTH_STATE.w_IB_B] = W_B
        out.SetFromVector(x)


def _simulate(platform, n_samples):
    """The platform's measurement after each of the samples t_1 .. t_n, and its context."""
    builder = DiagramBuilder()
    motion = builder.AddNamedSystem("motion", Motion())
    builder.AddNamedSystem("platform", platform)
    builder.Connect(motion.GetOutputPort("sensed_integrals"),
                    platform.GetInputPort("sensed_integrals"))
    builder.Connect(motion.GetOutputPort("truth_state"), platform.GetInputPort("truth_state"))
    simulator = Simulator(builder.Build())
    simulator.get_mutable_context().SetTime(T0)
    simulator.Initialize()
    context = platform.GetMyContextFromRoot(simulator.get_context())
    out = [platform.GetOutputPort("measurement").Eval(context).copy()]
    for k in range(1, n_samples + 1):
        simulator.AdvanceTo(T0 + (k + 0.5) * DT)
        out.append(platform.GetOutputPort("measurement").Eval(context).copy())
    return np.array(out), context


def _platform(grade, seed=0):
    return GyroStabilizedPlatform(grade, FRAME, DT, np.random.default_rng(seed), offset_s=T0)


def test_ports_and_structure():
    p = _platform(PlatformGrade())
    assert p.num_input_ports() == 2 and p.num_output_ports() == 1
    assert p.GetInputPort("sensed_integrals").size() == msg.SENSED_INTEGRALS.size
    assert p.GetInputPort("truth_state").size() == msg.TRUTH_STATE.size
    assert p.GetOutputPort("measurement").size() == msg.PLATFORM_MEASUREMENT.size == 6
    assert not p.HasAnyDirectFeedthrough()
    context = p.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1  # one group, read and written once
    assert context.get_discrete_state(0).size() == PLATFORM_STATE.size == 15
    layout = msg.PLATFORM_MEASUREMENT
    assert (PLATFORM_STATE.dW_P, PLATFORM_STATE.gimbal_angles) == (layout.dW_P,
                                                                  layout.gimbal_angles)
    np.testing.assert_array_equal(p.GetOutputPort("measurement").Eval(context), np.zeros(6))
    with pytest.raises(ValueError):
        GyroStabilizedPlatform(PlatformGrade(), FRAME, 0.0, np.random.default_rng(0))


def test_system_equals_the_reference_chain_with_every_error_on():
    """Reference: :func:`platform_sample` applied to the exact increments R_LI (W_I(t_k) -
    W_I(t_{k-1})) and the true attitudes R_LI R_IB(t_k), with sample k's normals row k mod B
    of block k div B (``default_rng(SeedSequence([noise_seed, b])).standard_normal((B, 6))``,
    B = ``NOISE_BLOCK_SAMPLES``); the drift coefficients inflated so the platform turns by a
    measurable angle. The latch sets the gimbal angles at T0 (bias, no noise) and dW = 0; the first
    increment covers [T0, T0 + dt], whatever W_I(T0)."""
    grade = dataclasses.replace(PlatformGrade(), free_drift_sigma_deg_h=3600.0,
                                acceleration_drift_sigma_deg_h_per_g=3600.0,
                                unbalance_drift_sigma_deg_h_per_g=3600.0,
                                rigidity_drift_sigma_deg_h_per_g2=3600.0)
    platform = _platform(grade, seed=21)
    n = 40
    out, context = _simulate(platform, n)
    e = platform.errors
    rng = np.random.default_rng(np.random.SeedSequence([platform.noise_seed, 0]))
    block = rng.standard_normal((NOISE_BLOCK_SAMPLES, 6))
    R_LB0 = R_LI @ quat_to_rotmat(_q_IB(T0))
    np.testing.assert_allclose(out[0], np.concatenate(
        [np.zeros(3), np.array(pitch_yaw_roll_from_rotmat(e.R_HB @ R_LB0)) + e.gimbal_bias]),
        rtol=0, atol=1e-15)
    eps = np.zeros(3)
    for k in range(1, n + 1):
        t0, t1 = T0 + (k - 1) * DT, T0 + k * DT
        z = block[k - 1]
        reading, angles, eps = platform_sample(e, eps, R_LI @ (_W_I(t1) - _W_I(t0)),
                                               R_LI @ quat_to_rotmat(_q_IB(t1)), t1 - t0, z)
        np.testing.assert_allclose(out[k, :3], reading, rtol=0, atol=1e-13)
        np.testing.assert_allclose(out[k, 3:], angles, rtol=0, atol=1e-13)
    assert np.linalg.norm(eps) > 1e-4  # the drift is in play
    np.testing.assert_allclose(platform.drift_angle(context), eps, rtol=1e-12)
    np.testing.assert_allclose(platform.R_PL(context), platform_R_PL(e.R_HB, eps), atol=1e-15)
    x = platform.state_vector(context)
    assert x[PLATFORM_STATE.index("k")] == n and x[PLATFORM_STATE.index("latched")] == 1.0


def test_system_free_drift_and_error_free_increments():
    """Reference: error-free but for the free drift, dW_P = R_PL R_LI f_I dt with R_PL the
    exact rotation by eps = eps_CB (t - T0), and eps itself is eps_CB (t - T0)."""
    free = np.array([3600.0, -7200.0, 1800.0])  # deg/h: 1, 2, 0.5 deg/s, to be visible
    platform = _platform(PlatformGrade.only(free_drift_expected_deg_h=free.tolist()))
    n = 25
    out, context = _simulate(platform, n)
    eps_now = free * DEG_H * n * DT
    np.testing.assert_allclose(platform.drift_angle(context), eps_now, rtol=1e-12)
    eps_start = free * DEG_H * (n - 1) * DT
    np.testing.assert_allclose(out[n, :3], drift_rotation(eps_start) @ R_LI @ F_I * DT,
                               rtol=0, atol=1e-13)
    R_LB = R_LI @ quat_to_rotmat(_q_IB(T0 + n * DT))
    np.testing.assert_allclose(out[n, 3:], pitch_yaw_roll_from_rotmat(drift_rotation(eps_now)
                                                                      @ R_LB), atol=1e-13)


def test_sample_normals_are_rows_of_seeded_blocks_in_any_order():
    """Reference: the definition: sample k's 6 normals are row k mod B of block k div B,
    whatever order they are asked in (the cached block is a cache, not state), the same for
    another platform of the same seed."""
    p, twin = _platform(PlatformGrade(), seed=4), _platform(PlatformGrade(), seed=4)
    assert NOISE_BLOCK_SAMPLES == 1000

    def block(b):
        rng = np.random.default_rng(np.random.SeedSequence([p.noise_seed, b]))
        return rng.standard_normal((NOISE_BLOCK_SAMPLES, 6))

    blocks = {b: block(b) for b in (0, 1, 5)}
    for k in (0, 999, 1000, 3, 5432, 1999, 0, 5000):
        b, row = divmod(k, NOISE_BLOCK_SAMPLES)
        z = p.sample_normals(k)
        assert isinstance(z, list) and z == blocks[b][row].tolist()
        assert twin.sample_normals(k) == z
    assert p.sample_normals(0) != p.sample_normals(NOISE_BLOCK_SAMPLES)


def test_same_seed_same_outputs():
    grade = PlatformGrade()
    a, _ = _simulate(_platform(grade, seed=5), 10)
    b, _ = _simulate(_platform(grade, seed=5), 10)
    c, _ = _simulate(_platform(grade, seed=6), 10)
    np.testing.assert_array_equal(a, b)
    assert np.all(a[1:] != c[1:])
