"""The SINS error model (seed paper section III, eq. (1), (2), shaping filters) and the grades.

References: the unit definitions (1 deg/h = pi / 648000 rad/s, 1 ug = 9.80665e-6 m/s^2,
sqrt(h) = 60 sqrt(s)); eq. (1) and (2) term by term, each switched on alone; the correlation
K = sigma^2 exp(-|tau| / T) of the shaping filter; the Allan closed forms of IEEE Std 952
(white rate noise N / sqrt(tau), first-order Markov) for the generated noise.
"""

import dataclasses
import math

import numpy as np
import pytest

from lvnav.analysis.allan import (
    AllanCurve,
    allan_deviation,
    log_spaced_taus,
    markov_allan_variance,
    random_walk_coefficient,
)
from lvnav.models.grades import AccelerometerGrade, GyroGrade
from lvnav.sensors.inertial_errors import (
    ImuErrors,
    corrupt_increment_sequence,
    corrupt_increments,
    corrupt_increments_floats,
    draw_imu_errors,
    draw_markov_state,
    imu_error_floats,
)

DT = 0.01  # s, the IMU's 100 Hz
G0 = 9.80665
DEG_H = math.pi / 648000.0  # rad/s
ZERO6 = np.zeros(6)


def _errors(accel=None, gyro=None, seed=0) -> ImuErrors:
    accel = AccelerometerGrade.errors_off() if accel is None else accel
    gyro = GyroGrade.errors_off() if gyro is None else gyro
    return draw_imu_errors(accel, gyro, np.random.default_rng(seed))


def _one(dv, dtheta, errors, state=ZERO6, seed=1):
    return corrupt_increments(np.asarray(dv, float), np.asarray(dtheta, float), DT, errors,
                              state, np.random.default_rng(seed))


# -- grades ---------------------------------------------------------------------------------

def test_grade_defaults_and_si_conversions():
    """Reference: the documented [EST] defaults and the unit definitions."""
    g, a = GyroGrade(), AccelerometerGrade()
    assert (g.bias_deg_h, g.arw_deg_per_sqrt_h, g.markov_sigma_deg_h, g.markov_time_s,
            g.scale_factor_ppm, g.misalignment_arcsec, g.g_sensitivity_deg_h_per_g,
            g.white_noise_only) == (1.0, 0.05, 0.5, 300.0, 100.0, 30.0, 1.0, False)
    assert (a.bias_ug, a.vrw_m_s_per_sqrt_h, a.markov_sigma_ug, a.markov_time_s,
            a.scale_factor_ppm, a.misalignment_arcsec) == (100.0, 0.03, 30.0, 300.0, 200.0, 30.0)
    assert g.bias_si == pytest.approx(4.8481368e-6, rel=1e-7)
    assert g.arw_si == pytest.approx(math.radians(0.05) / 60.0)
    assert g.misalignment_si == pytest.approx(30.0 / 206264.806, rel=1e-8)
    assert g.g_sensitivity_si == pytest.approx(DEG_H / G0)
    assert a.bias_si == pytest.approx(100e-6 * G0)
    assert a.vrw_si == pytest.approx(0.0005)
    assert a.scale_factor_si == pytest.approx(2e-4)


def test_grade_validation_and_helpers():
    """Reference: definition: terms are >= 0, the correlation time > 0; ``only`` zeroes the
    rest."""
    with pytest.raises(ValueError):
        GyroGrade(bias_deg_h=-1.0)
    with pytest.raises(ValueError):
        AccelerometerGrade(markov_time_s=0.0)
    only = GyroGrade.only(scale_factor_ppm=50.0)
    assert only.scale_factor_ppm == 50.0
    assert dataclasses.replace(only, scale_factor_ppm=0.0) == GyroGrade.errors_off()
    assert AccelerometerGrade.only().bias_ug == 0.0


# -- each term alone ------------------------------------------------------------------------

def test_errors_off_gives_the_exact_increments():
    """Reference: eq. (1), (2) with every coefficient zero: the measurement is the truth,
    bitwise (and ImuErrors.none() is the same as a draw from errors-off grades)."""
    dv, dtheta = np.array([0.098, -0.003, 0.0021]), np.array([1e-3, -2e-4, 5e-5])
    for errors in (_errors(), ImuErrors.none()):
        dv_S, dtheta_S, state = _one(dv, dtheta, errors)
        assert np.array_equal(dv_S, dv) and np.array_equal(dtheta_S, dtheta)
        assert np.array_equal(state, ZERO6)


def test_scale_factor_scales_the_sensed_quantity():
    """Reference: eq. (2) omega_x6 (eq. (1) mu_x3 likewise): a pure rotation about X gives
    dtheta_x (1 + sf) and nothing on Y, Z; the error grows with the sensed quantity."""
    e = _errors(AccelerometerGrade.only(scale_factor_ppm=200.0),
                GyroGrade.only(scale_factor_ppm=100.0), seed=3)
    sf_g, sf_a = e.M_g[0, 0] - 1.0, e.M_a[0, 0] - 1.0
    assert 1e-6 < abs(sf_g) < 5e-4 and 1e-6 < abs(sf_a) < 1e-3
    for dtheta_x in (0.01, 0.02):
        _, dtheta_S, _ = _one(np.zeros(3), [dtheta_x, 0.0, 0.0], e)
        assert dtheta_S[0] == pytest.approx((1.0 + sf_g) * dtheta_x, rel=1e-14)
        assert dtheta_S[1] == 0.0 and dtheta_S[2] == 0.0
    dv_S, _, _ = _one([G0 * DT, 0.0, 0.0], np.zeros(3), e)
    assert dv_S[0] == pytest.approx((1.0 + sf_a) * G0 * DT, rel=1e-14)
    assert np.array_equal(e.M_g - np.diag(np.diag(e.M_g)), np.zeros((3, 3)))


def test_misalignment_couples_axes():
    """Reference: eq. (2) omega_y6, omega_z6: a rotation about X appears on Y and Z by the
    misalignment angles M_g[1, 0], M_g[2, 0]; the X gyro reads it unscaled."""
    e = _errors(gyro=GyroGrade.only(misalignment_arcsec=30.0), seed=4)
    assert np.array_equal(np.diag(e.M_g), np.ones(3))
    dtheta_x = 0.01
    _, dtheta_S, _ = _one(np.zeros(3), [dtheta_x, 0.0, 0.0], e)
    assert dtheta_S[0] == dtheta_x
    assert dtheta_S[1] == pytest.approx(e.M_g[1, 0] * dtheta_x, rel=1e-14)
    assert dtheta_S[2] == pytest.approx(e.M_g[2, 0] * dtheta_x, rel=1e-14)
    assert 1e-7 < abs(e.M_g[1, 0]) < 1e-3  # a small angle, rad
    # eq. (1): a specific force along Z_B leaks into X by mu_x5 = M_a[0, 2]
    ea = _errors(AccelerometerGrade.only(misalignment_arcsec=30.0), seed=5)
    dv_S, _, _ = _one([0.0, 0.0, 0.1], np.zeros(3), ea)
    assert dv_S[0] == pytest.approx(ea.M_a[0, 2] * 0.1, rel=1e-14) and dv_S[2] == 0.1


def test_bias_gives_b_dt():
    """Reference: eq. (1) mu_i1, eq. (2) omega_i1: at rest the increments are b dt."""
    e = _errors(AccelerometerGrade.only(bias_ug=100.0), GyroGrade.only(bias_deg_h=1.0), seed=6)
    dv_S, dtheta_S, _ = _one(np.zeros(3), np.zeros(3), e)
    assert np.allclose(dv_S, e.bias_accel_S * DT, rtol=1e-14, atol=0.0)
    assert np.allclose(dtheta_S, e.bias_gyro_S * DT, rtol=1e-14, atol=0.0)
    assert np.all(np.abs(e.bias_gyro_S) > 0.0)
    assert np.all(np.abs(e.bias_gyro_S) < 5.0 * DEG_H)


def test_g_sensitivity_drift_is_proportional_to_specific_force():
    """Reference: eq. (2) omega_i3..5: drift G n over the sample, G dv; no rotation, and the
    accelerometers read the specific force exactly."""
    e = _errors(gyro=GyroGrade.only(g_sensitivity_deg_h_per_g=1.0), seed=7)
    dv = np.array([3.0 * G0 * DT, 0.2 * G0 * DT, 0.0])
    dv_S, dtheta_S, _ = _one(dv, np.zeros(3), e)
    assert np.array_equal(dv_S, dv)
    assert np.allclose(dtheta_S, e.G_g @ (dv / DT) * DT, rtol=1e-13, atol=0.0)
    _, doubled, _ = _one(2.0 * dv, np.zeros(3), e)
    assert np.allclose(doubled, 2.0 * dtheta_S, rtol=1e-14, atol=0.0)
    _, at_zero_g, _ = _one(np.zeros(3), np.zeros(3), e)
    assert np.array_equal(at_zero_g, np.zeros(3))


def test_draws_have_the_grade_sigmas():
    """Reference: each drawn term is N(0, grade sigma): sample standard deviations of 3000
    runs within 10 % (the 1-sigma sampling error is 1.3 %)."""
    accel, gyro = AccelerometerGrade(), GyroGrade()
    rng = np.random.default_rng(8)
    runs = [draw_imu_errors(accel, gyro, rng) for _ in range(3000)]
    off = ~np.eye(3, dtype=bool)
    checks = [
        (np.array([r.bias_gyro_S for r in runs]), gyro.bias_si),
        (np.array([r.bias_accel_S for r in runs]), accel.bias_si),
        (np.array([np.diag(r.M_g) - 1.0 for r in runs]), gyro.scale_factor_si),
        (np.array([np.diag(r.M_a) - 1.0 for r in runs]), accel.scale_factor_si),
        (np.array([r.M_g[off] for r in runs]), gyro.misalignment_si),
        (np.array([r.M_a[off] for r in runs]), accel.misalignment_si),
        (np.array([r.G_g.ravel() for r in runs]), gyro.g_sensitivity_si),
    ]
    for values, sigma in checks:
        assert np.all(np.abs(values.std(axis=0) / sigma - 1.0) < 0.10)


def test_draws_are_deterministic_and_terms_independent():
    """Reference: DESIGN section 7: same seed, same draws; different seeds differ; the fixed
    draw order means switching one term off leaves the others' draws unchanged."""
    a, g = AccelerometerGrade(), GyroGrade()
    e1, e2 = _errors(a, g, seed=9), _errors(a, g, seed=9)
    assert np.array_equal(e1.M_g, e2.M_g) and np.array_equal(e1.bias_accel_S, e2.bias_accel_S)
    assert not np.array_equal(e1.M_g, _errors(a, g, seed=10).M_g)
    no_sf = _errors(a, dataclasses.replace(g, scale_factor_ppm=0.0), seed=9)
    assert np.array_equal(no_sf.bias_gyro_S, e1.bias_gyro_S)
    assert np.array_equal(no_sf.G_g, e1.G_g)
    assert np.array_equal(no_sf.M_g[~np.eye(3, dtype=bool)], e1.M_g[~np.eye(3, dtype=bool)])
    with pytest.raises(ValueError):
        e1.M_g[0, 0] = 2.0  # a run's constants are read-only


def test_noise_is_deterministic_per_generator():
    """Reference: DESIGN section 7: the same generator state gives the same sample."""
    e = _errors(AccelerometerGrade(), GyroGrade(), seed=11)
    first = _one([0.1, 0.0, 0.0], [0.0, 0.01, 0.0], e, seed=5)
    again = _one([0.1, 0.0, 0.0], [0.0, 0.01, 0.0], e, seed=5)
    other = _one([0.1, 0.0, 0.0], [0.0, 0.01, 0.0], e, seed=6)
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))
    assert not np.array_equal(first[1], other[1])


# -- the shaping filter ---------------------------------------------------------------------

def test_white_noise_only_replaces_the_markov_term_by_its_intensity():
    """Reference: the paper's simplification: int K dtau = 2 sigma^2 T, so the effective
    random walk is sqrt(N^2 + 2 sigma^2 T) and the Markov term is off."""
    g = GyroGrade(white_noise_only=True)
    a = AccelerometerGrade(white_noise_only=True)
    e = _errors(a, g)
    expected = math.sqrt(g.arw_si**2 + 2.0 * g.markov_sigma_si**2 * g.markov_time_s)
    assert e.arw_rad_per_sqrt_s == pytest.approx(expected, rel=1e-14)
    assert e.vrw_m_s_per_sqrt_s == pytest.approx(
        math.sqrt(a.vrw_si**2 + 2.0 * a.markov_sigma_si**2 * a.markov_time_s), rel=1e-14)
    assert e.gyro_markov.sigma == 0.0 and e.accel_markov.sigma == 0.0
    assert np.array_equal(draw_markov_state(e, np.random.default_rng(0)), ZERO6)


# -- the float path against the numpy path --------------------------------------------------

class _Given:
    """A stand-in generator that hands :func:`corrupt_increments` the normals it is given."""

    def __init__(self, normals):
        self._normals = normals

    def standard_normal(self, size):
        assert size == self._normals.size
        return self._normals


def _random_grades(rng):
    """Grades with every term either off (one in five) or log-uniform from 1e-2 to 10 times the
    default, the Markov time from 1 to 3000 s, white-noise-only at random."""
    def term(default):
        return 0.0 if rng.random() < 0.2 else default * 10.0 ** rng.uniform(-2.0, 1.0)

    a, g = AccelerometerGrade(), GyroGrade()
    accel = AccelerometerGrade(
        bias_ug=term(a.bias_ug), vrw_m_s_per_sqrt_h=term(a.vrw_m_s_per_sqrt_h),
        markov_sigma_ug=term(a.markov_sigma_ug), markov_time_s=10.0 ** rng.uniform(0.0, 3.5),
        scale_factor_ppm=term(a.scale_factor_ppm),
        misalignment_arcsec=term(a.misalignment_arcsec), white_noise_only=rng.random() < 0.3)
    gyro = GyroGrade(
        bias_deg_h=term(g.bias_deg_h), arw_deg_per_sqrt_h=term(g.arw_deg_per_sqrt_h),
        markov_sigma_deg_h=term(g.markov_sigma_deg_h), markov_time_s=10.0 ** rng.uniform(0.0, 3.5),
        scale_factor_ppm=term(g.scale_factor_ppm), misalignment_arcsec=term(g.misalignment_arcsec),
        g_sensitivity_deg_h_per_g=term(g.g_sensitivity_deg_h_per_g),
        white_noise_only=rng.random() < 0.3)
    return accel, gyro


def test_float_path_equals_the_numpy_path_on_100000_random_samples():
    """Reference: :func:`corrupt_increments` (numpy) on 100 000 random cases (1000 error draws
    of random grades, 100 random increments, sample lengths and Markov states each, the same
    12 normals): :func:`corrupt_increments_floats` gives the Markov states bitwise (the same
    elementwise operations in the same order), and the increments to rounding: numpy's 3x3
    matrix products are BLAS calls that may fuse multiply-adds in another order than the float
    path's left-to-right sums, so the bound is |float - numpy| <= 4 eps S, S the sum of the
    absolute values of every product and term of the element (a relative 9e-16 of the terms'
    size: each side is within 2 eps S of the exact value). With errors off (identity
    matrices) both are bitwise the truth."""
    eps = np.finfo(float).eps
    rng = np.random.default_rng(2024)
    n_errors, n_cases = 1000, 100
    bitwise = 0
    for _ in range(n_errors):
        e = draw_imu_errors(*_random_grades(rng), rng)
        c = imu_error_floats(e)
        markov0 = draw_markov_state(e, rng)
        dv = rng.standard_normal((n_cases, 3)) * 10.0 ** rng.uniform(-4.0, 0.5, (n_cases, 1))
        dtheta = rng.standard_normal((n_cases, 3)) * 10.0 ** rng.uniform(-6.0, -1.0, (n_cases, 1))
        dts = 10.0 ** rng.uniform(-3.0, -1.0, n_cases)
        states = markov0 * rng.uniform(-3.0, 3.0, (n_cases, 6))
        normals = rng.standard_normal((n_cases, 12))
        ref = np.empty((n_cases, 12))
        got = np.empty((n_cases, 12))
        as_floats = zip(dv.tolist(), dtheta.tolist(), dts.tolist(), states.tolist(),
                        normals.tolist(), strict=True)
        for i, (dv_i, dtheta_i, dt, st, w) in enumerate(as_floats):
            ref[i, 0:3], ref[i, 3:6], ref[i, 6:12] = corrupt_increments(
                dv[i], dtheta[i], dt, e, states[i], _Given(normals[i]))
            d, t, x = corrupt_increments_floats(dv_i, dtheta_i, dt, c, st, w)
            got[i] = d + t + x
        assert np.array_equal(got[:, 6:], ref[:, 6:])  # the Markov step: bitwise
        sq = np.sqrt(dts)[:, None]
        s_a = (np.abs(dv) @ np.abs(e.M_a).T + np.abs(e.bias_accel_S + states[:, 0:3]) * dts[:, None]
               + np.abs(e.vrw_m_s_per_sqrt_s * sq * normals[:, 0:3]))
        s_g = (np.abs(dtheta) @ np.abs(e.M_g).T
               + np.abs(e.bias_gyro_S + states[:, 3:6]) * dts[:, None]
               + np.abs(dv) @ np.abs(e.G_g).T + np.abs(e.arw_rad_per_sqrt_s * sq * normals[:, 3:6]))
        assert np.all(np.abs(got[:, 0:6] - ref[:, 0:6]) <= 4.0 * eps * np.hstack([s_a, s_g]))
        bitwise += int(np.sum(np.all(got == ref, axis=1)))
    assert bitwise > 0  # the two orders differ in the last bit only now and then
    none = imu_error_floats(ImuErrors.none())
    for i in range(100):
        w = normals[i].tolist()
        got = corrupt_increments_floats(tuple(dv[i].tolist()), tuple(dtheta[i].tolist()),
                                        float(dts[i]), none, (0.0,) * 6, w)
        assert list(got[0]) == dv[i].tolist() and list(got[1]) == dtheta[i].tolist()
        assert list(got[2]) == [0.0] * 6


# -- the generated noise, through the batch helper ------------------------------------------

def test_sequence_equals_the_per_sample_function():
    """Reference: :func:`corrupt_increments` called n times with one generator: the batch
    helper draws the same stream and gives the same increments and final state."""
    e = _errors(AccelerometerGrade(), GyroGrade(), seed=13)
    state0 = draw_markov_state(e, np.random.default_rng(14))
    rng_truth = np.random.default_rng(15)
    dv, dtheta = rng_truth.normal(0, 0.1, (50, 3)), rng_truth.normal(0, 1e-3, (50, 3))
    dv_b, dth_b, state_b = corrupt_increment_sequence(dv, dtheta, DT, e, state0,
                                                      np.random.default_rng(16))
    rng, state = np.random.default_rng(16), state0
    for k in range(50):
        dv_S, dtheta_S, state = corrupt_increments(dv[k], dtheta[k], DT, e, state, rng)
        assert np.allclose(dv_S, dv_b[k], rtol=1e-12, atol=1e-17)
        assert np.allclose(dtheta_S, dth_b[k], rtol=1e-12, atol=1e-19)
    assert np.allclose(state, state_b, rtol=1e-12, atol=1e-20)


def _stationary_run(accel, gyro, n=2**18, seed=17):
    """n samples at 100 Hz of an IMU at rest on the pad: 1 g up along X_B, Earth rate."""
    e = _errors(accel, gyro, seed=seed)
    dv = np.tile([G0 * DT, 0.0, 0.0], (n, 1))
    dtheta = np.tile([5.2e-5 * DT, 0.0, 4.4e-5 * DT], (n, 1))  # Earth rate at 37 deg latitude
    state0 = draw_markov_state(e, np.random.default_rng(seed + 1))
    dv_S, dtheta_S, _ = corrupt_increment_sequence(dv, dtheta, DT, e, state0,
                                                   np.random.default_rng(seed + 2))
    return dv_S / DT, dtheta_S / DT


@pytest.mark.parametrize("white_only", [False, True], ids=["markov", "white_noise_only"])
def test_generated_arw_and_vrw_match_the_grades(white_only):
    """Reference: sigma_A(tau) = N / sqrt(tau) read at tau = 1 s (IEEE Std 952) on 2^18
    samples (44 min) of a stationary IMU with the full default grade: the gyro ARW and the
    accelerometer VRW within 10 % of the grade (with ``white_noise_only``, of the effective
    sqrt(N^2 + 2 sigma^2 T))."""
    accel = AccelerometerGrade(white_noise_only=white_only)
    gyro = GyroGrade(white_noise_only=white_only)
    f_S, w_S = _stationary_run(accel, gyro)
    extra_g = 2.0 * gyro.markov_sigma_si**2 * gyro.markov_time_s if white_only else 0.0
    extra_a = 2.0 * accel.markov_sigma_si**2 * accel.markov_time_s if white_only else 0.0
    arw, vrw = math.sqrt(gyro.arw_si**2 + extra_g), math.sqrt(accel.vrw_si**2 + extra_a)
    taus = log_spaced_taus(DT, w_S.shape[0], max_fraction=0.004)  # 0.01 .. 10 s
    gyro_curve = allan_deviation(w_S, DT, taus)
    accel_curve = allan_deviation(f_S, DT, taus)
    for axis in range(3):
        one = gyro_curve._replace(adev=gyro_curve.adev[:, axis])
        assert random_walk_coefficient(one) == pytest.approx(arw, rel=0.10)
        one = accel_curve._replace(adev=accel_curve.adev[:, axis])
        assert random_walk_coefficient(one) == pytest.approx(vrw, rel=0.10)


def test_markov_term_in_the_increments_matches_its_closed_form():
    """Reference: the first-order Markov Allan closed form (IEEE Std 952) for the gyro drift
    omega_i2 alone, sigma = 100 deg/h, T = 1 s (scaled so 2^18 samples hold 2600 T), over tau
    from 0.1 to 30 s, within 10 %."""
    gyro = GyroGrade.only(markov_sigma_deg_h=100.0, markov_time_s=1.0)
    _, w_S = _stationary_run(AccelerometerGrade.errors_off(), gyro, seed=30)
    curve = allan_deviation(w_S[:, 1], DT, np.logspace(-1, math.log10(30.0), 15))
    expected = np.sqrt(markov_allan_variance(curve.tau_s, gyro.markov_sigma_si, 1.0))
    assert np.all(np.abs(curve.adev / expected - 1.0) < 0.10)


def test_default_grade_noise_has_the_promised_random_walk_and_bias_instability():
    """Reference: the closed-form Allan deviation of white noise plus a first-order Markov
    process (IEEE Std 952; lvnav.analysis.allan.markov_allan_variance) of the *default* grades,
    against 2^20 samples at 10 Hz (29 h, 350 correlation times) of the IMU's own generator:
    the whole curve within 10 % up to tau = 1 % of the record, the random-walk coefficient
    within 10 % of the grade's, and the bias instability (the curve's lowest point over that
    range / 0.664; with these grades the Markov shoulder keeps the curve falling, so the
    lowest point is at the range's end) within 10 % of the closed form's."""
    accel, gyro = AccelerometerGrade(), GyroGrade()
    dt, n = 0.1, 2**20
    e = _errors(accel, gyro, seed=41)
    dv = np.tile([G0 * dt, 0.0, 0.0], (n, 1))
    dtheta = np.zeros((n, 3))
    state0 = draw_markov_state(e, np.random.default_rng(42))
    dv_S, dtheta_S, _ = corrupt_increment_sequence(dv, dtheta, dt, e, state0,
                                                   np.random.default_rng(43))
    taus = log_spaced_taus(dt, n, max_fraction=0.01)
    for rate, white, sigma, T in ((dtheta_S[:, 2] / dt, gyro.arw_si, gyro.markov_sigma_si,
                                   gyro.markov_time_s),
                                  (dv_S[:, 1] / dt, accel.vrw_si, accel.markov_sigma_si,
                                   accel.markov_time_s)):
        curve = allan_deviation(rate, dt, taus)
        tau = curve.tau_s
        closed = AllanCurve(tau, np.sqrt(white * white / tau + markov_allan_variance(tau, sigma,
                                                                                    T)))
        assert np.all(np.abs(curve.adev / closed.adev - 1.0) < 0.10)
        assert random_walk_coefficient(curve) == pytest.approx(white, rel=0.10)
        # the lowest point over the range (bias_instability's first-minimum rule would stop at
        # a ripple of the simulated curve: here there is no floor before the range's end)
        b, expected_b = curve.adev.min() / 0.664, closed.adev.min() / 0.664
        assert b == pytest.approx(expected_b, rel=0.10)
