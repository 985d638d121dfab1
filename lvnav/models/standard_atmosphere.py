"""The U.S. Standard Atmosphere 1976 and its fast look-up table.

Summary
    Temperature, pressure, density and speed of sound of the U.S. Standard Atmosphere 1976
    (NOAA-S/T 76-1562, NASA-TM-X-74335) as a function of geometric altitude, and a fast scalar
    look-up of it for the per-step hot paths: the truth plant's (which multiplies the density by
    this run's dispersion, :mod:`lvnav.environment`) and the autopilot's nominal atmosphere.

Assumptions and limitations
    - ``standard_atmosphere`` is the standard computed from its defining equations, not
      interpolated from its printed tables:

      * below 86 km, the seven geopotential layers with their molecular-scale-temperature lapse
        rates and the hydrostatic closed forms (standard eqs. 18, 33a, 33b, 42, 50). The
        mean-molecular-weight ratio M/M0 of the standard's Table 8 (80 to 86 km, linearly
        interpolated in geometric altitude) IS applied to the kinetic temperature,
        T = T_M M/M0, so T joins the upper atmosphere's T7 = 186.8673 K at 86 km. Pressure,
        density and speed of sound depend on T_M only and are unaffected. The printed Table I
        lists T = T_M below 86 km, so between 80 and 86 km our T is lower than the printed one by
        up to 0.042 %.
      * from 86 to 1000 km, the four temperature segments (isothermal 86-91 km, elliptical
        91-110 km, linear 110-120 km, exponential 120-1000 km with T_inf = 1000 K and
        lambda = 0.01875 /km) and the number densities of N2, O, O2, Ar, He (from 86 km) and H
        (from 150 km) from the standard's diffusion/hydrostatic equations: eddy diffusion
        K(Z), molecular diffusion D_i = a_i (T/273.15)^b_i / n, thermal diffusion of He and H,
        the empirical vertical-transport terms of O, O2, Ar and He (the extra q term of O below
        97 km), and the escape flux of H referred to n_H(500 km) = 8.0e10 /m^3. The equations
        are integrated once, on a 10 m grid with the trapezoidal rule, the first time they are
        needed, and cached; a query interpolates log number density linearly on that grid and
        evaluates T exactly. density = sum n_i m_i / N_A, pressure = n k T.
      * above 86 km the standard defines no speed of sound; we return
        sqrt(gamma R* T / M) with the local mean molecular weight M and gamma = 1.4, which is
        continuous with the standard's value at 86 km.
    - The exact model is valid from -5 km to 1000 km and raises ``ValueError`` outside.
      ``AtmosphereTable.at`` never fails: below -5 km it returns the -5 km values; above 1000 km
      it keeps T and the speed of sound and lets pressure and density decay exponentially with
      the scale heights of its top interval (about 240 km for density in the US76 exosphere).

User guide
    >>> state = standard_atmosphere(10e3)             # AtmosphereState of floats
    >>> T, p, rho, a = default_table().at(10e3)      # the hot-path look-up, plain floats

The table holds plain attributes (floats and lists) and pickles.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from lvnav.earth import G0_M_S2

# ---------------------------------------------------------------------------------------------
# Constants of the standard (NOAA-S/T 76-1562, Part 1, Tables 2 to 7)
# ---------------------------------------------------------------------------------------------

STANDARD_GRAVITY_M_S2 = G0_M_S2
"""g0, sea-level gravity of the standard (the CGPM value), also g0' in m^2/(s^2 m') for
geopotential [m/s^2]."""
EARTH_RADIUS_US76_M = 6356766.0
"""r0, the effective Earth radius of the standard's geopotential and gravity law [m]."""
GAS_CONSTANT_J_KMOL_K = 8314.32
"""R*, the standard's universal gas constant [J/(kmol K)]."""
BOLTZMANN_J_K = 1.380622e-23
"""k, Boltzmann constant as adopted by the standard [J/K]."""
AVOGADRO_1_KMOL = 6.022169e26
"""N_A, Avogadro constant as adopted by the standard [1/kmol]."""
SEA_LEVEL_MOLAR_MASS_KG_KMOL = 28.9644
"""M0, mean molecular weight of sea-level air [kg/kmol]."""
SEA_LEVEL_TEMPERATURE_K = 288.15
"""T0, sea-level temperature [K]."""
SEA_LEVEL_PRESSURE_PA = 101325.0
"""P0, sea-level pressure [Pa]."""
HEAT_CAPACITY_RATIO = 1.40
"""gamma, ratio of specific heats of air [-]."""

MIN_ALTITUDE_M = -5000.0
"""Lowest geometric altitude of the standard [m]."""
MAX_ALTITUDE_M = 1000e3
"""Highest geometric altitude of the standard [m]."""
_UPPER_BASE_M = 86e3  # Z7, bottom of the diffusive upper atmosphere [m]

_G0 = STANDARD_GRAVITY_M_S2
_R0 = EARTH_RADIUS_US76_M
_RSTAR = GAS_CONSTANT_J_KMOL_K
_M0 = SEA_LEVEL_MOLAR_MASS_KG_KMOL

# Table 4: bases H_b of the geopotential layers [m'] and gradients L_M,b of T_M [K/m'].
_LAYER_BASE_M = np.array([0.0, 11e3, 20e3, 32e3, 47e3, 51e3, 71e3])
_LAYER_LAPSE_K_M = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])
_LAYER_TOP_M = 84852.0  # H_7, geopotential top of the last layer (86 km geometric) [m']

# Table 8: ratio M/M0 from 80 to 86 km geometric, every 0.5 km.
_MW_RATIO_ALTITUDE_M = np.linspace(80e3, 86e3, 13)
_MW_RATIO = np.array(
    [
        1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
        0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579,
    ]
)  # fmt: skip

# Table 5: temperature segments above 86 km (geometric).
_T7_K = 186.8673  # T at Z7 = 86 km and up to Z8 = 91 km [K]
_Z8_M = 91e3
_TC_K = 263.1905  # elliptical segment 91-110 km: T = Tc + A sqrt(1 - ((Z - Z8)/a)^2)
_ELLIPSE_A_K = -76.3232
_ELLIPSE_SEMI_AXIS_M = -19942.9
_Z9_M = 110e3
_T9_K = 240.0
_LAPSE_9_K_M = 12.0e-3  # linear segment 110-120 km [K/m]
_Z10_M = 120e3
_T10_K = 360.0
_T_INF_K = 1000.0  # exospheric temperature [K]
_LAMBDA_1_M = 0.01875e-3  # exponential segment 120-1000 km [1/m]

# Eddy diffusion: K7 below 95 km, falling to 0 at 115 km.
_K7_M2_S = 120.0
_EDDY_TOP_M = 115e3

# Species (Tables 3, 6, 7 and the 86 km / 500 km boundary values).
_SPECIES = ("N2", "O", "O2", "Ar", "He", "H")
_MOLAR_MASS_KG_KMOL = {
    "N2": 28.0134, "O": 15.9994, "O2": 31.9988, "Ar": 39.948, "He": 4.0026, "H": 1.00797,
}  # fmt: skip
_NUMBER_DENSITY_86KM_1_M3 = {
    "N2": 1.129794e20, "O": 8.6e16, "O2": 3.030898e19, "Ar": 1.351400e18, "He": 7.5817e14,
}  # fmt: skip
# Molecular diffusion D_i = a_i (T/273.15)^b_i / n: a_i [1/(m s)], b_i [-]; thermal diffusion
# alpha_i [-]; vertical transport Q_i [1/m^3], U_i [m], W_i [1/m^3].
_DIFFUSION = {
    "O": (6.986e20, 0.750, 0.00, -5.809644e-13, 56.90311e3, 2.706240e-14),
    "O2": (4.863e20, 0.750, 0.00, 1.366212e-13, 86.0e3, 8.333333e-14),
    "Ar": (4.487e20, 0.870, 0.00, 9.434079e-14, 86.0e3, 8.333333e-14),
    "He": (1.700e21, 0.691, -0.40, -2.457369e-13, 86.0e3, 6.666667e-13),
}
_O_LOW_Q_1_M3 = -3.416248e-12  # the second transport term of O, below u_O = 97 km
_O_LOW_U_M = 97e3
_O_LOW_W_1_M3 = 5.008765e-13
_H_A, _H_B, _H_ALPHA = 3.305e21, 0.500, -0.25
_H_BOTTOM_M = 150e3  # H is defined from 150 km
_Z11_M = 500e3  # reference height of H
_H_NUMBER_DENSITY_500KM_1_M3 = 8.0e10
_H_FLUX_1_M2_S = 7.2e11  # phi, upward escape flux of H
_N2_MIXED_TOP_M = 100e3  # below 100 km the mixture is treated with M = M0

_UPPER_GRID_STEP_M = 10.0


class AtmosphereState(NamedTuple):
    """State of the atmosphere at one or more geometric altitudes.

    Fields are floats for a scalar altitude and arrays of its shape for an array.
    """

    temperature_K: float | np.ndarray
    """Kinetic temperature [K]."""
    pressure_Pa: float | np.ndarray
    """Pressure [Pa]."""
    density_kg_m3: float | np.ndarray
    """Mass density [kg/m^3]."""
    speed_of_sound_m_s: float | np.ndarray
    """Speed of sound [m/s]; above 86 km sqrt(gamma R* T / M), see the module docstring."""


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """Molecular-scale temperature [K] and pressure [Pa] at each layer base (eqs. 33a, 33b)."""
    tm = [SEA_LEVEL_TEMPERATURE_K]
    p = [SEA_LEVEL_PRESSURE_PA]
    for b in range(len(_LAYER_BASE_M) - 1):
        dh = _LAYER_BASE_M[b + 1] - _LAYER_BASE_M[b]
        lapse = _LAYER_LAPSE_K_M[b]
        tm_next = tm[b] + lapse * dh
        if lapse == 0.0:
            p_next = p[b] * math.exp(-_G0 * _M0 * dh / (_RSTAR * tm[b]))
        else:
            p_next = p[b] * (tm[b] / tm_next) ** (_G0 * _M0 / (_RSTAR * lapse))
        tm.append(tm_next)
        p.append(p_next)
    return np.array(tm), np.array(p)


_LAYER_BASE_TM_K, _LAYER_BASE_P_PA = _layer_bases()


def _lower_atmosphere(z: np.ndarray) -> tuple[np.ndarray, ...]:
    """T, p, rho, a below 86 km from the hydrostatic closed forms; z geometric [m]."""
    h = _R0 * z / (_R0 + z)
    b = np.clip(np.searchsorted(_LAYER_BASE_M, h, side="right") - 1, 0, len(_LAYER_BASE_M) - 1)
    lapse = _LAYER_LAPSE_K_M[b]
    h_b = _LAYER_BASE_M[b]
    tm_b = _LAYER_BASE_TM_K[b]
    p_b = _LAYER_BASE_P_PA[b]
    tm = tm_b + lapse * (h - h_b)
    isothermal = lapse == 0.0
    exponent = _G0 * _M0 / (_RSTAR * np.where(isothermal, 1.0, lapse))
    p = np.where(
        isothermal,
        p_b * np.exp(-_G0 * _M0 * (h - h_b) / (_RSTAR * tm_b)),
        p_b * (tm_b / tm) ** exponent,
    )
    ratio = np.interp(z, _MW_RATIO_ALTITUDE_M, _MW_RATIO, left=1.0, right=_MW_RATIO[-1])
    temperature = tm * ratio
    density = p * _M0 / (_RSTAR * tm)
    speed_of_sound = np.sqrt(HEAT_CAPACITY_RATIO * _RSTAR * tm / _M0)
    return temperature, p, density, speed_of_sound


def _upper_temperature(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic temperature T [K] and dT/dZ [K/m] from 86 to 1000 km (Table 5 segments)."""
    z = np.asarray(z, dtype=float)
    temperature = np.full(z.shape, _T7_K)
    gradient = np.zeros(z.shape)

    ellipse = (z >= _Z8_M) & (z < _Z9_M)
    x = (z[ellipse] - _Z8_M) / _ELLIPSE_SEMI_AXIS_M
    root = np.sqrt(1.0 - x * x)
    temperature[ellipse] = _TC_K + _ELLIPSE_A_K * root
    gradient[ellipse] = -_ELLIPSE_A_K * x / (_ELLIPSE_SEMI_AXIS_M * root)

    linear = (z >= _Z9_M) & (z < _Z10_M)
    temperature[linear] = _T9_K + _LAPSE_9_K_M * (z[linear] - _Z9_M)
    gradient[linear] = _LAPSE_9_K_M

    exponential = z >= _Z10_M
    ratio = (_R0 + _Z10_M) / (_R0 + z[exponential])
    xi = (z[exponential] - _Z10_M) * ratio
    decay = (_T_INF_K - _T10_K) * np.exp(-_LAMBDA_1_M * xi)
    temperature[exponential] = _T_INF_K - decay
    gradient[exponential] = _LAMBDA_1_M * ratio * ratio * decay
    return temperature, gradient


def _eddy_diffusion(z: np.ndarray) -> np.ndarray:
    """Eddy-diffusion coefficient K(Z) [m^2/s] of the standard."""
    k = np.zeros(z.shape)
    k[z < 95e3] = _K7_M2_S
    band = (z >= 95e3) & (z < _EDDY_TOP_M)
    s = (z[band] - 95e3) ** 2
    k[band] = _K7_M2_S * np.exp(1.0 - 4.0e8 / (4.0e8 - s))
    return k


def _transport_term(species: str, z: np.ndarray) -> np.ndarray:
    """Empirical vertical-transport term v_i / (D_i + K) of O, O2, Ar, He [1/m] (Table 7)."""
    q, u, w = _DIFFUSION[species][3:]
    dz = z - u
    term = q * dz * dz * np.exp(-w * dz * dz * dz)
    if species == "O":
        low = z < _O_LOW_U_M
        dl = _O_LOW_U_M - z[low]
        term[low] += _O_LOW_Q_1_M3 * dl * dl * np.exp(-_O_LOW_W_1_M3 * dl * dl * dl)
    return term


def _cumulative_trapezoid(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Running trapezoidal integral of y(x) from x[0], same length as x."""
    out = np.zeros(y.shape)
    np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x), out=out[1:])
    return out


class _UpperProfile(NamedTuple):
    altitude_m: np.ndarray  # grid from 86 to 1000 km [m]
    log_number_density: dict  # species N2..He -> ln n on the grid [ln(1/m^3)]
    h_altitude_m: np.ndarray  # grid from 150 to 1000 km [m]
    h_log_number_density: np.ndarray  # ln n_H on that grid


@lru_cache(maxsize=1)
def _upper_profile() -> _UpperProfile:
    """Integrate the standard's species equations from 86 to 1000 km once (cached)."""
    step = _UPPER_GRID_STEP_M
    n_low = round((_N2_MIXED_TOP_M - _UPPER_BASE_M) / step) + 1
    n_high = round((MAX_ALTITUDE_M - _N2_MIXED_TOP_M) / step) + 1
    # 100 km appears twice, once as the top of the mixed region (M = M0) and once as the bottom
    # of the diffusive one, so that the trapezoidal rule never straddles the jump of M.
    z = np.concatenate(
        [
            np.linspace(_UPPER_BASE_M, _N2_MIXED_TOP_M, n_low),
            np.linspace(_N2_MIXED_TOP_M, MAX_ALTITUDE_M, n_high),
        ]
    )
    diffusive = np.arange(z.size) >= n_low
    temperature, gradient = _upper_temperature(z)
    gravity = _G0 * (_R0 / (_R0 + z)) ** 2
    g_over_rt = gravity / (_RSTAR * temperature)  # [kmol/(kg m)]
    log_t7_over_t = np.log(_T7_K / temperature)
    eddy = _eddy_diffusion(z)
    mass = _MOLAR_MASS_KG_KMOL

    def integrate(species: str, integrand: np.ndarray) -> np.ndarray:
        integral = _cumulative_trapezoid(integrand, z)
        return np.log(_NUMBER_DENSITY_86KM_1_M3[species]) + log_t7_over_t - integral

    def diffusing(species: str, n_mix: np.ndarray, m_mix: np.ndarray) -> np.ndarray:
        a, b, alpha = _DIFFUSION[species][:3]
        d = a * (temperature / 273.15) ** b / n_mix
        weight = d / (d + eddy)
        f = (
            g_over_rt * (d * mass[species] + eddy * m_mix) / (d + eddy)
            + alpha * weight * gradient / temperature
            + _transport_term(species, z)
        )
        return integrate(species, f)

    log_n = {}
    m_n2 = np.where(diffusive, mass["N2"], _M0)
    log_n["N2"] = integrate("N2", g_over_rt * m_n2)
    n_n2 = np.exp(log_n["N2"])
    # O and O2 diffuse through N2; above 100 km the mixture's M is that of N2.
    for species in ("O", "O2"):
        log_n[species] = diffusing(species, n_n2, m_n2)
    n_o = np.exp(log_n["O"])
    n_o2 = np.exp(log_n["O2"])
    # Ar and He diffuse through N2 + O + O2.
    n_mix = n_n2 + n_o + n_o2
    m_mix = np.where(
        diffusive, (n_n2 * mass["N2"] + n_o * mass["O"] + n_o2 * mass["O2"]) / n_mix, _M0
    )
    for species in ("Ar", "He"):
        log_n[species] = diffusing(species, n_mix, m_mix)

    # H from 150 km, referred to n_H(500 km), with its escape flux phi; K = 0 there.
    sub = z >= _H_BOTTOM_M
    z_h = z[sub]
    t_h = temperature[sub]
    n_heavy = sum(np.exp(log_n[s][sub]) for s in ("N2", "O", "O2", "Ar", "He"))
    d_h = _H_A * (t_h / 273.15) ** _H_B / n_heavy
    i11 = int(np.argmin(np.abs(z_h - _Z11_M)))
    t11 = t_h[i11]
    tau = _cumulative_trapezoid(g_over_rt[sub] * mass["H"], z_h)
    tau -= tau[i11]
    temperature_factor = (t_h / t11) ** (1.0 + _H_ALPHA)
    flux = _cumulative_trapezoid(temperature_factor * np.exp(tau) / d_h, z_h)
    flux -= flux[i11]
    n_h = (_H_NUMBER_DENSITY_500KM_1_M3 - _H_FLUX_1_M2_S * flux) * np.exp(-tau)
    n_h /= temperature_factor

    keep = np.ones(z.size, dtype=bool)
    keep[n_low - 1] = False  # drop the duplicate 100 km node (ln n is continuous there)
    keep_h = np.ones(z_h.size, dtype=bool)
    keep_h[:-1] = np.diff(z_h) > 0.0
    return _UpperProfile(
        altitude_m=z[keep],
        log_number_density={s: v[keep] for s, v in log_n.items()},
        h_altitude_m=z_h[keep_h],
        h_log_number_density=np.log(n_h[keep_h]),
    )


def _upper_number_densities(z: np.ndarray) -> dict[str, np.ndarray]:
    profile = _upper_profile()
    n = {
        s: np.exp(np.interp(z, profile.altitude_m, profile.log_number_density[s]))
        for s in _SPECIES[:-1]
    }
    n_h = np.exp(np.interp(z, profile.h_altitude_m, profile.h_log_number_density))
    n["H"] = np.where(z >= _H_BOTTOM_M, n_h, 0.0)
    return n


def _upper_atmosphere(z: np.ndarray) -> tuple[np.ndarray, ...]:
    """T, p, rho, a from 86 to 1000 km; z geometric [m]."""
    temperature, _ = _upper_temperature(z)
    n = _upper_number_densities(z)
    n_total = sum(n.values())
    mass_sum = sum(n[s] * _MOLAR_MASS_KG_KMOL[s] for s in _SPECIES)
    density = mass_sum / AVOGADRO_1_KMOL
    pressure = n_total * BOLTZMANN_J_K * temperature
    molar_mass = mass_sum / n_total
    speed_of_sound = np.sqrt(HEAT_CAPACITY_RATIO * _RSTAR * temperature / molar_mass)
    return temperature, pressure, density, speed_of_sound


def _checked_altitudes(altitude_m) -> tuple[np.ndarray, np.ndarray]:
    z = np.asarray(altitude_m, dtype=float)
    flat = np.atleast_1d(z).ravel()
    if flat.size and not np.all(np.isfinite(flat)):
        raise ValueError("altitude_m must be finite")
    if flat.size and (flat.min() < MIN_ALTITUDE_M or flat.max() > MAX_ALTITUDE_M):
        raise ValueError(
            f"altitude_m must lie in [{MIN_ALTITUDE_M:g}, {MAX_ALTITUDE_M:g}] m, the range of "
            f"the standard; got [{flat.min():g}, {flat.max():g}] m"
        )
    return z, flat


def standard_atmosphere(altitude_m) -> AtmosphereState:
    """The U.S. Standard Atmosphere 1976 at geometric altitude, from its defining equations.

    Args:
        altitude_m: geometric altitude above mean sea level [m], a float or an array, in
            [-5 km, 1000 km].

    Returns:
        AtmosphereState(temperature_K [K], pressure_Pa [Pa], density_kg_m3 [kg/m^3],
        speed_of_sound_m_s [m/s]): floats for a scalar input, arrays of the input's shape
        otherwise.

    Raises:
        ValueError: an altitude outside [-5 km, 1000 km] or not finite.

    The first call above 86 km integrates the species equations (about 0.1 s); later calls reuse
    the cached profile. See the module docstring for what is computed how.
    """
    z, flat = _checked_altitudes(altitude_m)
    out = [np.empty(flat.shape) for _ in range(4)]
    lower = flat < _UPPER_BASE_M
    if np.any(lower):
        for array, values in zip(out, _lower_atmosphere(flat[lower]), strict=True):
            array[lower] = values
    upper = ~lower
    if np.any(upper):
        for array, values in zip(out, _upper_atmosphere(flat[upper]), strict=True):
            array[upper] = values
    if z.ndim == 0:
        return AtmosphereState(*(float(array[0]) for array in out))
    return AtmosphereState(*(array.reshape(z.shape) for array in out))


def number_densities(altitude_m) -> dict[str, np.ndarray]:
    """Number densities of N2, O, O2, Ar, He and H of the standard above 86 km [1/m^3].

    Args:
        altitude_m: geometric altitude [m], scalar or array, in [86 km, 1000 km].

    Returns:
        A dict from species name to an array of the input's shape; H is zero below 150 km,
        where the standard does not define it.
    """
    z, flat = _checked_altitudes(altitude_m)
    if flat.size and flat.min() < _UPPER_BASE_M:
        raise ValueError("number densities are defined from 86 km")
    return {s: v.reshape(z.shape) for s, v in _upper_number_densities(flat).items()}


# ---------------------------------------------------------------------------------------------
# Fast scalar look-up
# ---------------------------------------------------------------------------------------------


class AtmosphereTable:
    """Fast scalar look-up of the standard atmosphere for the plant's per-step hot path.

    Built once from ``standard_atmosphere`` on a grid of ``fine_step_m`` below ``fine_top_m``
    and ``coarse_step_m`` above, with the kinks of the temperature profile (layer bases,
    86, 91, 100, 110, 115, 120 km) added as nodes. ``at`` interpolates log-linearly in pressure
    and density and linearly in temperature and speed of sound, with ``bisect`` on a list and
    plain float arithmetic (no numpy), agreeing with the exact model to about 2e-5.

    Outside the standard's range it never fails: below -5 km it returns the -5 km values;
    above 1000 km temperature and speed of sound stay at their 1000 km values and pressure and
    density decay exponentially with the scale heights of the top interval
    (``top_pressure_scale_height_m``, ``top_density_scale_height_m``).

    Args:
        fine_step_m: grid step below ``fine_top_m`` [m].
        coarse_step_m: grid step above ``fine_top_m`` [m].
        fine_top_m: altitude where the grid turns coarse [m].
    """

    def __init__(
        self, fine_step_m: float = 50.0, coarse_step_m: float = 500.0, fine_top_m: float = 150e3
    ):
        if not (fine_step_m > 0.0 and coarse_step_m > 0.0):
            raise ValueError("grid steps must be positive")
        if not MIN_ALTITUDE_M < fine_top_m < MAX_ALTITUDE_M:
            raise ValueError("fine_top_m must lie inside the standard's range")
        n_fine = math.ceil((fine_top_m - MIN_ALTITUDE_M) / fine_step_m)
        n_coarse = math.ceil((MAX_ALTITUDE_M - fine_top_m) / coarse_step_m)
        kinks_geopotential = np.append(_LAYER_BASE_M[1:], _LAYER_TOP_M)
        kinks = _R0 * kinks_geopotential / (_R0 - kinks_geopotential)
        z = np.unique(
            np.concatenate(
                [
                    np.linspace(MIN_ALTITUDE_M, fine_top_m, n_fine + 1),
                    np.linspace(fine_top_m, MAX_ALTITUDE_M, n_coarse + 1),
                    kinks[kinks < _UPPER_BASE_M],
                    [86e3, 91e3, 100e3, 110e3, 115e3, 120e3],
                ]
            )
        )
        state = standard_atmosphere(z)
        log_p = np.log(state.pressure_Pa)
        log_rho = np.log(state.density_kg_m3)
        dz = np.diff(z)
        self._altitude_m = z.tolist()
        self._inverse_step = (1.0 / dz).tolist()
        self._temperature = state.temperature_K[:-1].tolist()
        self._temperature_step = np.diff(state.temperature_K).tolist()
        self._log_pressure = log_p[:-1].tolist()
        self._log_pressure_step = np.diff(log_p).tolist()
        self._log_density = log_rho[:-1].tolist()
        self._log_density_step = np.diff(log_rho).tolist()
        self._speed_of_sound = state.speed_of_sound_m_s[:-1].tolist()
        self._speed_of_sound_step = np.diff(state.speed_of_sound_m_s).tolist()
        self._last = len(self._altitude_m) - 2
        self._bottom = tuple(float(v[0]) for v in state)
        self._top = tuple(float(v[-1]) for v in state)
        self.top_pressure_scale_height_m = float(dz[-1] / (log_p[-2] - log_p[-1]))
        """Pressure scale height used above 1000 km [m]."""
        self.top_density_scale_height_m = float(dz[-1] / (log_rho[-2] - log_rho[-1]))
        """Density scale height used above 1000 km [m]."""
        self._inverse_scale_p = 1.0 / self.top_pressure_scale_height_m
        self._inverse_scale_rho = 1.0 / self.top_density_scale_height_m

    @property
    def altitude_m(self) -> list[float]:
        """The table's altitude nodes [m] (a copy)."""
        return list(self._altitude_m)

    def at(self, altitude_m: float) -> tuple[float, float, float, float]:
        """Temperature [K], pressure [Pa], density [kg/m^3], speed of sound [m/s] at a float.

        Args:
            altitude_m: geometric altitude [m]; any finite float.
        """
        z = self._altitude_m
        if altitude_m <= z[0]:
            return self._bottom
        if altitude_m >= z[-1]:
            dz = altitude_m - z[-1]
            t, p, rho, a = self._top
            return (
                t,
                p * math.exp(-dz * self._inverse_scale_p),
                rho * math.exp(-dz * self._inverse_scale_rho),
                a,
            )
        i = bisect_right(z, altitude_m) - 1
        if i > self._last:
            i = self._last
        w = (altitude_m - z[i]) * self._inverse_step[i]
        return (
            self._temperature[i] + w * self._temperature_step[i],
            math.exp(self._log_pressure[i] + w * self._log_pressure_step[i]),
            math.exp(self._log_density[i] + w * self._log_density_step[i]),
            self._speed_of_sound[i] + w * self._speed_of_sound_step[i],
        )


_DEFAULT_TABLE: AtmosphereTable | None = None


def default_table() -> AtmosphereTable:
    """The module's shared ``AtmosphereTable`` with default grid, built on first use."""
    global _DEFAULT_TABLE
    if _DEFAULT_TABLE is None:
        _DEFAULT_TABLE = AtmosphereTable()
    return _DEFAULT_TABLE
