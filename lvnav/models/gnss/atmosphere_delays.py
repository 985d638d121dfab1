"""Propagation delays of GPS signals: Klobuchar ionosphere, Saastamoinen troposphere.

The broadcast models a receiver carries, for the truth (times this run's model errors) and the
onboard filters alike. The Klobuchar delay is a ground receiver's; ``ionospheric_delay_m``
scales it with the part of the ionosphere above a receiver in flight
(``ionosphere_height_factor``, a Chapman layer).

Angles in radians at the interface (the Klobuchar model converts to semicircles internally, as
IS-GPS-200 specifies it), delays in seconds (ionosphere, L1) or metres (troposphere). Latitude
and longitude are geodetic (WGS 84); elevation and azimuth are those of the satellite seen
from the receiver, azimuth from north towards east. Every function broadcasts over numpy
arrays.
"""

import math

import numpy as np

from lvnav.models.gnss.constants import PI, SECONDS_PER_DAY, C

HYDROSTATIC_SCALE_HEIGHT_M = 8.0e3
"""[m] scale height of the hydrostatic (dry) delay above the receiver, exp(-h / 8 km): the
pressure of the standard atmosphere falls to 26 % at 10 km and 0.3 % at 40 km; the exponential
gives 29 % and 0.7 %."""

WET_SCALE_HEIGHT_M = 2.0e3
"""[m] scale height of the wet delay (the water vapour stays in the lowest kilometres)."""

SEA_LEVEL_PRESSURE_HPA = 1013.25
"""[hPa] standard sea-level pressure."""

SEA_LEVEL_TEMPERATURE_K = 288.15
"""[K] standard sea-level temperature."""

SEA_LEVEL_RELATIVE_HUMIDITY = 0.5
"""[-] conventional relative humidity for the standard atmosphere."""

_KLOBUCHAR_NIGHT_DELAY_S = 5.0e-9
_KLOBUCHAR_PEAK_LOCAL_TIME_S = 50400.0
_KLOBUCHAR_MIN_PERIOD_S = 72000.0


def klobuchar_delay_s(
    ion_alpha, ion_beta, lat_rad, lon_rad, elevation_rad, azimuth_rad, gps_seconds
):
    """L1 ionospheric group delay [s] of the IS-GPS-200 single-frequency model (Figure 20-4).

    The broadcast model of Klobuchar: a half-cosine of local time over a constant night-time
    delay of 5 ns at the ionospheric pierce point (350 km), times the obliquity factor
    F = 1 + 16 (0.53 - E)^3. The computation is in semicircles, as specified.

    Args:
        ion_alpha: alpha_0..alpha_3 [s, s/semicircle, s/semicircle^2, s/semicircle^3].
        ion_beta: beta_0..beta_3 [s, s/semicircle, s/semicircle^2, s/semicircle^3].
        lat_rad, lon_rad: receiver geodetic latitude and longitude [rad].
        elevation_rad: satellite elevation [rad]; values below 0 are taken as 0 (the model
            is defined above the horizon; a receiver in flight can see satellites below it).
        azimuth_rad: satellite azimuth, from north towards east [rad].
        gps_seconds: GPS time [s]; only its value modulo one day is used (seconds of the GPS
            week do).

    Returns:
        T_iono [s], the L1 delay (multiply by c for metres; by (f_L1/f_L2)^2 for L2).
    """
    alpha = np.asarray(ion_alpha, dtype=float)
    beta = np.asarray(ion_beta, dtype=float)
    if alpha.shape != (4,) or beta.shape != (4,):
        raise ValueError("ion_alpha and ion_beta must each hold four coefficients")
    phi_u = np.asarray(lat_rad, dtype=float) / PI
    lambda_u = np.asarray(lon_rad, dtype=float) / PI
    E = np.maximum(np.asarray(elevation_rad, dtype=float), 0.0) / PI
    A = np.asarray(azimuth_rad, dtype=float)

    psi = 0.0137 / (E + 0.11) - 0.022  # Earth-centred angle to the pierce point [semicircles]
    phi_i = np.clip(phi_u + psi * np.cos(A), -0.416, 0.416)
    lambda_i = lambda_u + psi * np.sin(A) / np.cos(phi_i * PI)
    phi_m = phi_i + 0.064 * np.cos((lambda_i - 1.617) * PI)  # geomagnetic latitude
    t = np.mod(4.32e4 * lambda_i + np.asarray(gps_seconds, dtype=float), SECONDS_PER_DAY)
    obliquity = 1.0 + 16.0 * (0.53 - E) ** 3
    amplitude = np.maximum(np.polynomial.polynomial.polyval(phi_m, alpha), 0.0)
    period = np.maximum(np.polynomial.polynomial.polyval(phi_m, beta), _KLOBUCHAR_MIN_PERIOD_S)
    x = 2.0 * PI * (t - _KLOBUCHAR_PEAK_LOCAL_TIME_S) / period
    day = amplitude * (1.0 - x**2 / 2.0 + x**4 / 24.0)
    return obliquity * (_KLOBUCHAR_NIGHT_DELAY_S + np.where(np.abs(x) < 1.57, day, 0.0))


IONOSPHERE_PEAK_HEIGHT_M = 350.0e3
"""[m] height of the electron-density peak of the Chapman layer (the Klobuchar shell)."""

IONOSPHERE_SCALE_HEIGHT_M = 70.0e3
"""[m] scale height of the Chapman layer."""


def ionosphere_height_factor(height_m, peak_m=IONOSPHERE_PEAK_HEIGHT_M,
                             scale_m=IONOSPHERE_SCALE_HEIGHT_M):
    """Fraction of the vertical electron content above a height: a Chapman layer.

    With N(z) = N_m exp((1 - z - e^-z) / 2), z = (h - h_m) / H, the content above h is, in
    closed form, erf(e^(-z/2) / sqrt 2) of the total: 1.000 up to 150 km, 0.68 at the peak
    (350 km), 0.27 at 500 km, 0.065 at 700 km, 0.008 at 1000 km, 3e-4 at 1450 km. The
    Klobuchar delay (a ground receiver's) is scaled by it for a receiver high in or above the
    ionosphere. Limitations: one layer, no plasmasphere (a few TECU above 1000 km in reality),
    the same factor for every line of sight (the obliquity is the ground receiver's).
    """
    from scipy.special import erf  # deferred: scipy.special costs ~0.5 s to import

    z = (np.asarray(height_m, dtype=float) - peak_m) / scale_m
    return erf(np.exp(-0.5 * z) / math.sqrt(2.0))


def ionosphere_height_factor_rate(height_m, height_rate_m_s, peak_m=IONOSPHERE_PEAK_HEIGHT_M,
                                  scale_m=IONOSPHERE_SCALE_HEIGHT_M):
    """d/dt of ``ionosphere_height_factor`` for a height changing at height_rate, 1/s."""
    z = (np.asarray(height_m, dtype=float) - peak_m) / scale_m
    w = np.exp(-0.5 * z)
    return -math.sqrt(2.0 / math.pi) * np.exp(-0.5 * w * w) * w / (2.0 * scale_m) \
        * height_rate_m_s


def ionospheric_delay_m(ion_alpha, ion_beta, lat_rad, lon_rad, height_m, elevation_rad,
                        azimuth_rad, gps_seconds):
    """L1 code delay, m: c Klobuchar(lat, lon, E, A, t) times ``ionosphere_height_factor``."""
    return (C * klobuchar_delay_s(ion_alpha, ion_beta, lat_rad, lon_rad, elevation_rad,
                                  azimuth_rad, gps_seconds)
            * ionosphere_height_factor(height_m))


def water_vapour_pressure_hpa(temperature_k, relative_humidity):
    """Partial pressure of water vapour [hPa] from relative humidity (Magnus-Tetens).

    e = RH * 6.1078 exp(17.27 T_C / (T_C + 237.3)), T_C in deg C: 8.5 hPa at 15 deg C and
    50 %.

    Args:
        temperature_k: air temperature [K].
        relative_humidity: [-], 0 to 1.
    """
    t_c = np.asarray(temperature_k, dtype=float) - 273.15
    return np.asarray(relative_humidity, dtype=float) * 6.1078 * np.exp(17.27 * t_c / (t_c + 237.3))


def saastamoinen_zenith_delays_m(
    pressure_hpa, temperature_k, water_vapour_pressure_hpa, lat_rad, height_m
):
    """Hydrostatic and wet zenith tropospheric delays [m] of Saastamoinen's model (1972).

    ZHD = 0.002277 P / f and ZWD = 0.002277 (1255 / T + 0.05) e / f, with
    f = 1 - 0.00266 cos(2 phi) - 0.00028 H (H in km) the variation of gravity at the
    centroid of the column.

    Args:
        pressure_hpa: total pressure P at the receiver [hPa].
        temperature_k: temperature T at the receiver [K].
        water_vapour_pressure_hpa: partial pressure e of water vapour at the receiver [hPa]
            (``water_vapour_pressure_hpa(T, RH)`` converts relative humidity).
        lat_rad: geodetic latitude phi [rad].
        height_m: receiver height H [m].

    Returns:
        (zenith_hydrostatic_delay_m, zenith_wet_delay_m).
    """
    f = (
        1.0
        - 0.00266 * np.cos(2.0 * np.asarray(lat_rad, dtype=float))
        - 0.00028e-3 * np.asarray(height_m, dtype=float)
    )
    scale = 0.002277 / f
    hydrostatic = scale * np.asarray(pressure_hpa, dtype=float)
    wet = (
        scale
        * (1255.0 / np.asarray(temperature_k, dtype=float) + 0.05)
        * np.asarray(water_vapour_pressure_hpa, dtype=float)
    )
    return hydrostatic, wet


def saastamoinen_zenith_delay_m(
    pressure_hpa, temperature_k, water_vapour_pressure_hpa, lat_rad, height_m
):
    """Total zenith tropospheric delay [m] of Saastamoinen's model: the sum of
    ``saastamoinen_zenith_delays_m`` (same arguments), about 2.4 m at sea level."""
    hydrostatic, wet = saastamoinen_zenith_delays_m(
        pressure_hpa, temperature_k, water_vapour_pressure_hpa, lat_rad, height_m
    )
    return hydrostatic + wet


def tropospheric_mapping_function(elevation_rad):
    """Slant-to-zenith ratio of the tropospheric delay, Black and Eisner (1984).

    m(E) = 1.001 / sqrt(0.002001 + sin^2 E), the mapping function of RTCA DO-229 (WAAS MOPS):
    close to 1 / sin E above 15 deg, and finite at the horizon (22.4), where 1 / sin E is not.
    The same function serves the hydrostatic and the wet delays.

    Args:
        elevation_rad: satellite elevation [rad]; values below 0 are taken as 0.
    """
    sin_e = np.sin(np.maximum(np.asarray(elevation_rad, dtype=float), 0.0))
    return 1.001 / np.sqrt(0.002001 + sin_e**2)


def tropospheric_delay_m(
    elevation_rad,
    height_m,
    lat_rad=0.0,
    pressure_hpa=SEA_LEVEL_PRESSURE_HPA,
    temperature_k=SEA_LEVEL_TEMPERATURE_K,
    relative_humidity=SEA_LEVEL_RELATIVE_HUMIDITY,
):
    """Slant tropospheric delay [m] for a receiver at any height, vanishing above the air.

    The Saastamoinen zenith delays for the given sea-level conditions, each scaled by the
    part of the atmosphere above the receiver, exp(-h / 8 km) for the hydrostatic and
    exp(-h / 2 km) for the wet delay (``HYDROSTATIC_SCALE_HEIGHT_M``, ``WET_SCALE_HEIGHT_M``),
    times the Black-Eisner mapping function. Below 1 % of the sea-level value above 37 km.

    Limitations: the mapping function is that of a ground receiver; for satellites below
    the local horizon (seen from altitude) the elevation is taken as 0.

    Args:
        elevation_rad: satellite elevation seen from the receiver [rad].
        height_m: receiver height above sea level [m].
        lat_rad: geodetic latitude [rad].
        pressure_hpa, temperature_k, relative_humidity: sea-level conditions [hPa], [K], [-]
            (defaults: the standard atmosphere with 50 % humidity).
    """
    hydrostatic, wet = saastamoinen_zenith_delays_m(
        pressure_hpa,
        temperature_k,
        water_vapour_pressure_hpa(temperature_k, relative_humidity),
        lat_rad,
        0.0,
    )
    h = np.asarray(height_m, dtype=float)
    zenith = hydrostatic * np.exp(-h / HYDROSTATIC_SCALE_HEIGHT_M) + wet * np.exp(
        -h / WET_SCALE_HEIGHT_M
    )
    return zenith * tropospheric_mapping_function(elevation_rad)
