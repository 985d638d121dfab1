"""Tests of the ionospheric (Klobuchar) and tropospheric (Saastamoinen) delay models.

References: IS-GPS-200 Figure 20-4 (the single-frequency ionospheric algorithm, transcribed
below step by step in semicircles, independently of the vectorized implementation) with the
broadcast coefficients of brdc1820.10n and BRDM00DLR_S_20230730000_01D_MN.rnx; Saastamoinen
(1972) at standard sea-level conditions (about 2.3 m hydrostatic plus about 0.1 m wet);
the Black-Eisner mapping function of RTCA DO-229; the Chapman layer above a receiver in flight
integrated numerically (scipy quad).
"""

import math

import numpy as np
import pytest
from conftest import gnss_path
from scipy.integrate import quad

from lvnav.models.gnss import (
    ionosphere_height_factor,
    klobuchar_delay_s,
    read_navigation_file,
    saastamoinen_zenith_delay_m,
    saastamoinen_zenith_delays_m,
    tropospheric_delay_m,
    tropospheric_mapping_function,
    water_vapour_pressure_hpa,
)
from lvnav.models.gnss.atmosphere_delays import ionosphere_height_factor_rate

GPS_PI = 3.1415926535898


def klobuchar_figure_20_4(alpha, beta, lat_rad, lon_rad, elevation_rad, azimuth_rad, gps_s):
    """IS-GPS-200 Figure 20-4, one scalar at a time, every angle in semicircles."""
    phi_u = lat_rad / GPS_PI
    lambda_u = lon_rad / GPS_PI
    E = elevation_rad / GPS_PI
    A = azimuth_rad / GPS_PI
    psi = 0.0137 / (E + 0.11) - 0.022
    phi_i = phi_u + psi * math.cos(A * GPS_PI)
    if phi_i > 0.416:
        phi_i = 0.416
    elif phi_i < -0.416:
        phi_i = -0.416
    lambda_i = lambda_u + psi * math.sin(A * GPS_PI) / math.cos(phi_i * GPS_PI)
    phi_m = phi_i + 0.064 * math.cos((lambda_i - 1.617) * GPS_PI)
    t = 4.32e4 * lambda_i + gps_s
    while t >= 86400.0:
        t -= 86400.0
    while t < 0.0:
        t += 86400.0
    F = 1.0 + 16.0 * (0.53 - E) ** 3
    PER = sum(beta[n] * phi_m**n for n in range(4))
    if PER < 72000.0:
        PER = 72000.0
    x = 2.0 * GPS_PI * (t - 50400.0) / PER
    AMP = sum(alpha[n] * phi_m**n for n in range(4))
    if AMP < 0.0:
        AMP = 0.0
    if abs(x) < 1.57:
        return F * (5.0e-9 + AMP * (1.0 - x**2 / 2.0 + x**4 / 24.0))
    return F * 5.0e-9


@pytest.fixture(scope="module", params=["brdc1820.10n", "BRDM00DLR_S_20230730000_01D_MN.rnx"])
def coefficients(request):
    nav = read_navigation_file(gnss_path(request.param))
    return nav.ion_alpha, nav.ion_beta


# (lat, lon, elevation, azimuth) [deg], GPS seconds of week: day and night, both hemispheres,
# the pierce-point latitude clamp at +-0.416 semicircles, Kourou, low elevations.
POINTS = [
    (40.0, -100.0, 20.0, 210.0, 593100.0),
    (-30.0, 150.0, 60.0, 45.0, 50000.0),
    (5.2, -52.8, 10.0, 90.0, 345600.0 + 15 * 3600.0),
    (80.0, 0.0, 5.0, 0.0, 345600.0 + 13 * 3600.0),
    (-75.0, 30.0, 15.0, 180.0, 7200.0),
    (0.0, 179.0, 90.0, 0.0, 86399.0),
    (52.0, 4.4, 35.0, 300.0, 400000.0),
]


def test_matches_the_figure_20_4_transcription(coefficients):
    """Vectorized model = the step-by-step transcription at each point, to 1e-12 relative."""
    alpha, beta = coefficients
    lat, lon, el, az, t = (np.array(column) for column in zip(*POINTS, strict=True))
    delay = klobuchar_delay_s(
        alpha, beta, np.deg2rad(lat), np.deg2rad(lon), np.deg2rad(el), np.deg2rad(az), t
    )
    expected = [
        klobuchar_figure_20_4(alpha, beta, *np.deg2rad([a, b, c, d]), s) for a, b, c, d, s in POINTS
    ]
    np.testing.assert_allclose(delay, expected, rtol=1e-12, atol=0)
    assert np.all((delay > 1e-9) & (delay < 100e-9))  # 0.3 to 30 m at L1


def test_night_is_five_nanoseconds_times_obliquity(coefficients):
    """At 02:00 local time the delay is the constant term: 5 ns * F, F = 1 + 16 (0.53 - E)^3."""
    alpha, beta = coefficients
    elevation_deg = np.array([5.0, 10.0, 30.0, 60.0, 90.0])
    E = elevation_deg / 180.0
    # Azimuth 0: the pierce point has the user's longitude 0, so local time = GPS time of day.
    delay = klobuchar_delay_s(alpha, beta, 0.3, 0.0, np.deg2rad(elevation_deg), 0.0, 7200.0)
    np.testing.assert_allclose(delay, 5e-9 * (1 + 16 * (0.53 - E) ** 3), rtol=1e-12)
    # The obliquity factor alone: 1.00 at zenith, about 3 at 5 deg.
    assert delay[-1] == pytest.approx(5e-9, rel=1e-3) and 2.9 < delay[0] / delay[-1] < 3.1


def test_daytime_maximum_at_14h_local(coefficients):
    """At zenith over longitude 90 deg E the delay peaks at 14:00 local time (08:00 GPS time)
    and drops back to the night value outside the half-cosine."""
    alpha, beta = coefficients
    t = np.arange(0.0, 86400.0, 60.0)
    delay = klobuchar_delay_s(alpha, beta, np.deg2rad(20.0), np.deg2rad(90.0), np.pi / 2, 0.0, t)
    local_peak_s = (t[np.argmax(delay)] + 6 * 3600.0) % 86400.0
    assert local_peak_s == 14 * 3600.0
    assert delay.max() > 2 * delay.min()
    assert delay.min() == pytest.approx(5e-9 * (1 + 16 * 0.03**3), rel=1e-12)


def test_below_horizon_is_taken_at_the_horizon(coefficients):
    """A negative elevation (a receiver at altitude) gives the horizon value, not a pole."""
    alpha, beta = coefficients
    args = (alpha, beta, 0.1, 0.2)
    assert klobuchar_delay_s(*args, -0.2, 1.0, 40000.0) == klobuchar_delay_s(
        *args, 0.0, 1.0, 40000.0
    )


def test_saastamoinen_standard_sea_level():
    """1013.25 hPa, 288.15 K, 50 % humidity (e = 8.5 hPa): hydrostatic 2.31 m, wet 0.085 m,
    total between 2.3 and 2.5 m; and over 0 to 100 % humidity the total stays in that band."""
    e = water_vapour_pressure_hpa(288.15, 0.5)
    assert e == pytest.approx(8.52, abs=0.05)
    hydrostatic, wet = saastamoinen_zenith_delays_m(1013.25, 288.15, e, np.deg2rad(45.0), 0.0)
    assert hydrostatic == pytest.approx(0.002277 * 1013.25, rel=1e-12)  # f = 1 at 45 deg
    assert 0.07 < wet < 0.10
    total = saastamoinen_zenith_delay_m(1013.25, 288.15, e, np.deg2rad(45.0), 0.0)
    assert 2.3 < total < 2.5
    humidity = np.linspace(0.0, 1.0, 11)
    band = saastamoinen_zenith_delay_m(
        1013.25, 288.15, water_vapour_pressure_hpa(288.15, humidity), np.deg2rad(5.2), 0.0
    )
    assert np.all((band > 2.3) & (band < 2.5))


def test_mapping_function():
    """Black-Eisner: exactly 1 at zenith, within 0.5 % of 1 / sin E at 30 deg, 22.4 at the
    horizon (and below it)."""
    m = tropospheric_mapping_function(np.deg2rad([90.0, 30.0, 0.0, -3.0]))
    assert m[0] == pytest.approx(1.0, abs=1e-15)
    assert m[1] == pytest.approx(2.0, rel=5e-3)
    assert m[2] == pytest.approx(22.38, abs=0.01) and m[3] == m[2]


def test_tropospheric_delay_vanishes_with_altitude():
    """The slant delay falls monotonically with height and is below 1 % of its sea-level value
    above 40 km (0.7 % from the 8 km hydrostatic scale height); at sea level it is the
    Saastamoinen zenith delay times the mapping function."""
    elevation = np.deg2rad(np.array([5.0, 15.0, 45.0, 90.0]))[:, None]
    height = np.array([0.0, 1e3, 5e3, 10e3, 20e3, 40e3, 60e3, 100e3])[None, :]
    delay = tropospheric_delay_m(elevation, height)
    assert np.all(np.diff(delay, axis=1) < 0)
    assert np.all(delay[:, 5:] < 0.01 * delay[:, :1])
    e = water_vapour_pressure_hpa(288.15, 0.5)
    zenith = saastamoinen_zenith_delay_m(1013.25, 288.15, e, 0.0, 0.0)
    np.testing.assert_allclose(
        delay[:, 0], zenith * tropospheric_mapping_function(elevation[:, 0]), rtol=1e-12
    )


def test_ionosphere_height_factor_is_the_chapman_content():
    """Reference: the Chapman profile exp((1 - z - e^-z) / 2) integrated numerically above h,
    over its total; the rate against a central difference."""
    def profile(h):
        z = (h - 350e3) / 70e3
        return math.exp(0.5 * (1.0 - z - math.exp(-z)))

    total = quad(profile, -400e3, 4000e3, limit=200)[0]
    for h in (0.0, 200e3, 350e3, 500e3, 1000e3):
        above = quad(profile, h, 4000e3, limit=200)[0]
        assert ionosphere_height_factor(h) == pytest.approx(above / total, abs=1e-6)
    h, hdot = 420e3, 3000.0
    fd = (ionosphere_height_factor(h + 1.0) - ionosphere_height_factor(h - 1.0)) / 2.0 * hdot
    assert ionosphere_height_factor_rate(h, hdot) == pytest.approx(fd, rel=1e-6)
