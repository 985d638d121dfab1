"""Validation of lvnav.earth: WGS-84 constants, zonal gravitation, GMST and GPS time.

Each test names its reference: a closed form, a published value, or a public data product.
"""

import datetime
import math

import numpy as np
import pytest
from numpy.polynomial import legendre
from numpy.testing import assert_allclose, assert_array_equal

from lvnav import earth

RNG_SEED = 20240611


def _random_points(n, r_min=6.35e6, r_max=4.2e7, seed=RNG_SEED):
    """Random positions (m), uniform in direction, radius between r_min and r_max."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * rng.uniform(r_min, r_max, size=(n, 1))


def _zonal_term_potential(p, n):
    """Degree-n zonal term -GM/r J_n (a/r)^n P_n(z/r), P_n from numpy's Legendre basis."""
    r = np.linalg.norm(p, axis=-1)
    jn = {2: earth.J2, 3: earth.J3, 4: earth.J4}[n]
    pn = legendre.Legendre.basis(n)(p[..., 2] / r)
    return -earth.GM_M3_S2 / r * jn * (earth.A_M / r) ** n * pn


def _central_difference_gradient(f, p, h):
    """Gradient of a scalar field f at points p (n, 3) by central differences of step h (m)."""
    grad = np.empty_like(p)
    for i in range(3):
        dp = np.zeros(3)
        dp[i] = h
        grad[:, i] = (f(p + dp) - f(p - dp)) / (2.0 * h)
    return grad


def test_derived_wgs84_constants_match_nima_tr8350_2_table_3_3():
    # NIMA TR8350.2 table 3.3: b = 6356752.3142 m, e^2 = 6.69437999014e-3.
    assert_allclose(earth.B_M, 6356752.3142, atol=1e-4)
    assert_allclose(earth.E2, 6.69437999014e-3, rtol=1e-11)
    assert earth.G0_M_S2 == 9.80665


@pytest.mark.parametrize("n_zonal", [0, 2, 3, 4])
def test_gravitation_equals_central_difference_gradient_of_potential(n_zonal):
    p = _random_points(40)

    def potential(q):
        return earth.gravitational_potential(q, n_zonal)

    numerical = _central_difference_gradient(potential, p, h=10.0)
    # Rounding of U (~6e7 m^2/s^2) over 2h = 20 m bounds the agreement near 1e-8 m/s^2.
    assert_allclose(earth.gravitation(p, n_zonal), numerical, rtol=0.0, atol=2e-8)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_each_zonal_term_equals_gradient_of_its_legendre_potential(n):
    # Reference: the degree-n term of U written with numpy's Legendre P_n, differentiated
    # numerically; the term alone is small, so this checks J3 and J4 to 1e-7 relative.
    p = _random_points(40)
    numerical = _central_difference_gradient(lambda q: _zonal_term_potential(q, n), p, h=10.0)
    previous = 0 if n == 2 else n - 1
    term = earth.gravitation(p, n) - earth.gravitation(p, previous)
    scale = np.max(np.abs(numerical))
    assert_allclose(term, numerical, rtol=0.0, atol=1e-7 * scale)


def test_central_field_is_gm_over_r_squared_towards_the_centre():
    p = _random_points(20)
    r = np.linalg.norm(p, axis=1, keepdims=True)
    assert_allclose(earth.gravitation(p, 0), -earth.GM_M3_S2 * p / r**3, rtol=1e-14)


def test_j2_gravitation_matches_textbook_closed_form():
    # Vallado, Fundamentals of Astrodynamics, J2 acceleration: a_xy = -GM xy/r^3 [1 - 3/2 J2
    # (a/r)^2 (5 z^2/r^2 - 1)], a_z = -GM z/r^3 [1 - 3/2 J2 (a/r)^2 (5 z^2/r^2 - 3)].
    p = _random_points(20)
    x, y, z = p.T
    r = np.linalg.norm(p, axis=1)
    k = 1.5 * earth.J2 * (earth.A_M / r) ** 2
    s = 5.0 * z**2 / r**2
    c = -earth.GM_M3_S2 / r**3
    expected = np.stack(
        [c * x * (1 - k * (s - 1)), c * y * (1 - k * (s - 1)), c * z * (1 - k * (s - 3))], axis=1
    )
    assert_allclose(earth.gravitation(p, 2), expected, rtol=1e-13)


@pytest.mark.parametrize("n_zonal", [0, 2, 3, 4])
def test_scalar_gravitation_xyz_agrees_with_vectorized_gravitation(n_zonal):
    p = _random_points(200, r_min=6.3e6)
    g = earth.gravitation(p, n_zonal)
    g_scalar = np.array([earth.gravitation_xyz(*map(float, q), n_zonal) for q in p])
    assert_allclose(g_scalar, g, rtol=0.0, atol=1e-12 * np.max(np.linalg.norm(g, axis=1)))
    one = earth.gravitation_xyz(7e6, 1e5, 2e6, n_zonal)
    assert isinstance(one, tuple) and all(isinstance(v, float) for v in one)
    # Per point, relative to that point's |g|.
    rel = np.linalg.norm(g_scalar - g, axis=1) / np.linalg.norm(g, axis=1)
    assert np.max(rel) < 1e-12


def test_single_point_and_public_gravity_names_agree_with_gravitation():
    p = np.array([6.0e6, -2.0e6, 3.0e6])
    g = earth.gravitation(p, 4)
    assert g.shape == (3,)
    assert_array_equal(earth.gravity_E(p, 4), g)
    assert_array_equal(earth.gravity_I(p, 4), g)
    assert_array_equal(earth.gravitation(p[np.newaxis], 4)[0], g)


@pytest.mark.parametrize("bad", [1, 5, -1])
def test_unsupported_zonal_degree_is_rejected(bad):
    with pytest.raises(ValueError):
        earth.gravitation(np.array([7e6, 0.0, 0.0]), bad)
    with pytest.raises(ValueError):
        earth.gravitation_xyz(7e6, 0.0, 0.0, bad)


def test_surface_gravity_with_j2_matches_wgs84_somigliana_normal_gravity():
    # NIMA TR8350.2 table 3.4: normal gravity 9.7803253359 m/s^2 at the equator and
    # 9.8321849378 m/s^2 at the poles. A J2 field plus centrifugal term is within 0.05 %.
    g_equator = earth.gravity_plus_centrifugal_E(np.array([earth.A_M, 0.0, 0.0]), 2)
    g_pole = earth.gravity_plus_centrifugal_E(np.array([0.0, 0.0, earth.B_M]), 2)
    assert_allclose(np.linalg.norm(g_equator), 9.7803253359, rtol=5e-4)
    assert_allclose(np.linalg.norm(g_pole), 9.8321849378, rtol=5e-4)
    # A plumb line points down the normal at the equator and the poles.
    assert_allclose(g_equator[1:], 0.0, atol=1e-15)
    assert_allclose(g_pole[:2], 0.0, atol=1e-15)
    assert g_equator[0] < 0.0 and g_pole[2] < 0.0


def test_centrifugal_term_is_omega_squared_times_axis_distance():
    p = _random_points(10)
    extra = earth.gravity_plus_centrifugal_E(p, 2) - earth.gravitation(p, 2)
    w2 = earth.OMEGA_E_RAD_S**2
    assert_allclose(extra[:, :2], w2 * p[:, :2], rtol=1e-9)
    assert_allclose(extra[:, 2], 0.0, atol=1e-15)


def test_julian_date_of_j2000_and_of_vallado_example_3_5():
    assert earth.julian_date(datetime.datetime(2000, 1, 1, 12)) == 2451545.0
    # Vallado, Fundamentals of Astrodynamics, example 3-5: 1992-08-20 12:14 -> JD 2448855.009722.
    assert_allclose(
        earth.julian_date(datetime.datetime(1992, 8, 20, 12, 14)), 2448855.009722, atol=1e-6
    )
    aware = datetime.datetime(2000, 1, 1, 13, tzinfo=datetime.timezone(datetime.timedelta(hours=1)))
    assert earth.julian_date(aware) == 2451545.0


def test_gmst_at_j2000_is_the_iau_1982_defining_value():
    # IAU 1982 (Aoki et al. 1982): GMST at 2000-01-01 12:00 UT1 is 67310.54841 s = 280.46061837 deg.
    gmst = earth.gmst_rad(datetime.datetime(2000, 1, 1, 12))
    assert_allclose(math.degrees(gmst), 280.46061837, atol=1e-8)


def test_gmst_matches_vallado_example_3_5():
    # Vallado, Fundamentals of Astrodynamics, example 3-5: 1992-08-20 12:14 UT1 gives
    # GMST = 152.578787886 deg.
    gmst = earth.gmst_rad(datetime.datetime(1992, 8, 20, 12, 14))
    assert_allclose(math.degrees(gmst), 152.578787886, atol=1e-6)


def test_gmst_advances_at_the_wgs84_earth_rate():
    # The IAU 1982 sidereal rate (1.00273790935 rev per solar day) and OMEGA_E agree to 1e-8.
    t0 = datetime.datetime(2010, 7, 1, 3)
    one_hour = earth.gmst_rad(t0 + datetime.timedelta(hours=1)) - earth.gmst_rad(t0)
    assert_allclose(one_hour, earth.OMEGA_E_RAD_S * 3600.0, rtol=1e-7)


def test_sidereal_angle_is_s0_plus_omega_t_vectorized():
    t = np.array([0.0, 1.0, 600.0])
    assert_allclose(earth.sidereal_angle(t, 0.3), 0.3 + earth.OMEGA_E_RAD_S * t, rtol=1e-15)
    assert_allclose(earth.sidereal_angle(10.0, 0.3, t0_s=10.0), 0.3)


def test_leap_second_table_matches_iers_bulletin_c():
    table = dict(earth.LEAP_SECONDS)
    assert table[datetime.datetime(1999, 1, 1)] == 13
    assert table[datetime.datetime(2006, 1, 1)] == 14
    assert table[datetime.datetime(2009, 1, 1)] == 15
    assert table[datetime.datetime(2012, 7, 1)] == 16
    assert table[datetime.datetime(2015, 7, 1)] == 17
    assert table[datetime.datetime(2017, 1, 1)] == 18
    values = [v for _, v in earth.LEAP_SECONDS]
    assert values == list(range(1, len(values) + 1))


def test_gps_minus_utc_steps_at_the_leap_second():
    assert earth.gps_minus_utc_s(datetime.datetime(1980, 1, 6)) == 0
    assert earth.gps_minus_utc_s(datetime.datetime(2016, 12, 31, 23, 59, 59)) == 17
    assert earth.gps_minus_utc_s(datetime.datetime(2017, 1, 1)) == 18
    assert earth.gps_minus_utc_s(datetime.datetime(2024, 6, 1)) == 18
    with pytest.raises(ValueError):
        earth.gps_minus_utc_s(datetime.datetime(1980, 1, 5))


@pytest.mark.parametrize(
    ("utc", "week", "seconds"),
    [
        # GPS epoch.
        (datetime.datetime(1980, 1, 6), 0, 0.0),
        # First week rollover, 1999-08-22 00:00:00 GPS (13 leap seconds).
        (datetime.datetime(1999, 8, 21, 23, 59, 47), 1024, 0.0),
        # Second week rollover, 2019-04-07 00:00:00 GPS (18 leap seconds).
        (datetime.datetime(2019, 4, 6, 23, 59, 42), 2048, 0.0),
        # IGS final orbit igs15904.sp3 (GPS week 1590, day 4), header "## 1590 345600.0":
        # 2010-07-01 00:00:00 GPS = 2010-06-30 23:59:45 UTC (15 leap seconds).
        (datetime.datetime(2010, 6, 30, 23, 59, 45), 1590, 345600.0),
        # CNES/GRGS orbit grg21553.sp3, header "## 2155 259200.0": 2021-04-28 00:00:00 GPS.
        (datetime.datetime(2021, 4, 27, 23, 59, 42), 2155, 259200.0),
        # Monday 2012-02-13 10:00:00 UTC, GPS week 1675 (began Sunday 2012-02-12), 15 s.
        (datetime.datetime(2012, 2, 13, 10), 1675, 86400.0 + 36000.0 + 15.0),
    ],
)
def test_gps_week_and_seconds_of_published_instants(utc, week, seconds):
    assert earth.utc_to_gps_week_seconds(utc) == (week, seconds)


def test_gps_week_seconds_keep_microseconds():
    utc = datetime.datetime(2010, 6, 30, 23, 59, 45, 250000)
    week, seconds = earth.utc_to_gps_week_seconds(utc)
    assert week == 1590
    assert_allclose(seconds, 345600.25, atol=1e-9)
