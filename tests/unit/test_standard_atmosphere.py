"""Tests of lvnav.models.standard_atmosphere.

Validated: the U.S. Standard Atmosphere 1976 of ``standard_atmosphere`` against the printed
tables of the standard; the fast ``AtmosphereTable`` against the exact model.
"""

import math
import pickle

import numpy as np
import pytest

from lvnav.models import standard_atmosphere as atm

# U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 (NASA-TM-X-74335), Part 4, Table I,
# "Temperature, pressure, and density for geometric altitudes in metric units", as printed:
# (altitude [km], T [K], p [Pa], rho [kg/m^3], document page). Below 86 km the printed T is the
# molecular-scale temperature T_M (the tables were computed with M = M0).
TABLE_I_BELOW_86_KM = [
    (-5.0, 320.676, 1.7776e5, 1.9311e0, 51),
    (0.0, 288.150, 1.01325e5, 1.2250e0, 53),
    (1.0, 281.651, 8.9876e4, 1.1117e0, 53),
    (2.0, 275.154, 7.9501e4, 1.0066e0, 53),
    (5.0, 255.676, 5.4048e4, 7.3643e-1, 55),
    (10.0, 223.252, 2.6499e4, 4.1351e-1, 57),
    (11.0, 216.774, 2.2699e4, 3.6480e-1, 59),
    (15.0, 216.650, 1.2111e4, 1.9476e-1, 59),
    (20.0, 216.650, 5.5293e3, 8.8910e-2, 61),
    (25.0, 221.552, 2.5492e3, 4.0084e-2, 61),
    (30.0, 226.509, 1.1970e3, 1.8410e-2, 63),
    (32.0, 228.490, 8.8906e2, 1.3555e-2, 63),
    (36.0, 239.282, 4.9852e2, 7.2579e-3, 63),
    (40.0, 250.350, 2.8714e2, 3.9957e-3, 65),
    (45.0, 264.164, 1.4910e2, 1.9663e-3, 65),
    (47.4, 270.650, 1.1022e2, 1.4187e-3, 65),
    (50.0, 270.650, 7.9779e1, 1.0269e-3, 65),
    (55.0, 260.771, 4.2525e1, 5.6810e-4, 65),
    (60.0, 247.021, 2.1958e1, 3.0968e-4, 67),
    (65.0, 233.292, 1.0929e1, 1.6321e-4, 67),
    (70.0, 219.585, 5.2209e0, 8.2829e-5, 67),
    (75.0, 208.399, 2.3881e0, 3.9921e-5, 67),
    (80.0, 198.639, 1.0524e0, 1.8458e-5, 67),
    (85.0, 188.893, 4.4568e-1, 8.2196e-6, 67),
    (86.0, 186.87, 3.7338e-1, 6.958e-6, 68),
]

# The same Table I, 86 to 1000 km (pages 68-73). T at 700 and 900 km is the standard's
# defining T(Z) rounded to the printed two decimals.
TABLE_I_ABOVE_86_KM = [
    (90.0, 186.87, 1.8359e-1, 3.416e-6),
    (100.0, 195.08, 3.2011e-2, 5.604e-7),
    (110.0, 240.00, 7.1042e-3, 9.708e-8),
    (120.0, 360.00, 2.5382e-3, 2.222e-8),
    (150.0, 634.39, 4.5422e-4, 2.076e-9),
    (200.0, 854.56, 8.4736e-5, 2.541e-10),
    (300.0, 976.01, 8.7704e-6, 1.916e-11),
    (400.0, 995.83, 1.4518e-6, 2.803e-12),
    (500.0, 999.24, 3.0236e-7, 5.215e-13),
    (600.0, 999.85, 8.2130e-8, 1.137e-13),
    (700.0, 999.97, 3.1908e-8, 3.070e-14),
    (800.0, 999.99, 1.7036e-8, 1.136e-14),
    (900.0, 1000.00, 1.0873e-8, 5.759e-15),
    (1000.0, 1000.00, 7.5138e-9, 3.561e-15),
]


def _relative_error(value, reference):
    return abs(value / reference - 1.0)


# --- standard_atmosphere against the printed table -------------------------------------------


@pytest.mark.parametrize(("altitude_km", "T", "p", "rho", "page"), TABLE_I_BELOW_86_KM)
def test_standard_atmosphere_matches_table_i_below_86_km(altitude_km, T, p, rho, page):
    state = atm.standard_atmosphere(altitude_km * 1e3)
    assert _relative_error(state.temperature_K, T) < 1e-3, f"T, Table I page {page}"
    assert _relative_error(state.pressure_Pa, p) < 1e-3, f"p, Table I page {page}"
    assert _relative_error(state.density_kg_m3, rho) < 1e-3, f"rho, Table I page {page}"


@pytest.mark.parametrize(("altitude_km", "T", "p", "rho"), TABLE_I_ABOVE_86_KM)
def test_standard_atmosphere_matches_table_i_above_86_km(altitude_km, T, p, rho):
    state = atm.standard_atmosphere(altitude_km * 1e3)
    assert _relative_error(state.temperature_K, T) < 1e-2
    assert _relative_error(state.pressure_Pa, p) < 5e-2
    assert _relative_error(state.density_kg_m3, rho) < 5e-2


def test_standard_atmosphere_agrees_with_table_i_far_inside_the_tolerances():
    # Measured worst cases, pinned so that a regression of the integration shows: the exact
    # model reproduces the printed values to their printed precision.
    worst_lower = max(
        max(
            _relative_error(state.temperature_K, T),
            _relative_error(state.pressure_Pa, p),
            _relative_error(state.density_kg_m3, rho),
        )
        for z, T, p, rho, _ in TABLE_I_BELOW_86_KM
        for state in [atm.standard_atmosphere(z * 1e3)]
    )
    worst_upper = max(
        max(
            _relative_error(state.temperature_K, T),
            _relative_error(state.pressure_Pa, p),
            _relative_error(state.density_kg_m3, rho),
        )
        for z, T, p, rho in TABLE_I_ABOVE_86_KM
        for state in [atm.standard_atmosphere(z * 1e3)]
    )
    assert worst_lower < 5e-4  # T between 80 and 86 km, where we apply M/M0 (module docstring)
    assert worst_upper < 1e-3


def test_sea_level_and_tropopause_values():
    sea_level = atm.standard_atmosphere(0.0)
    assert sea_level.temperature_K == pytest.approx(288.15, abs=1e-12)
    assert sea_level.pressure_Pa == pytest.approx(101325.0, abs=1e-9)
    assert sea_level.density_kg_m3 == pytest.approx(1.2250, abs=5e-5)
    # Table III of the standard: C_s = 340.294 m/s at sea level.
    assert sea_level.speed_of_sound_m_s == pytest.approx(340.294, abs=5e-4)
    # 216.65 K is the tropopause temperature at H = 11 km geopotential, i.e. Z = 11.019 km;
    # at Z = 11 km geometric Table I prints 216.774 K.
    z_tropopause = atm.EARTH_RADIUS_US76_M * 11e3 / (atm.EARTH_RADIUS_US76_M - 11e3)
    assert atm.standard_atmosphere(z_tropopause).temperature_K == pytest.approx(216.65, abs=1e-9)
    assert atm.standard_atmosphere(11e3).temperature_K == pytest.approx(216.774, abs=5e-4)


def test_upper_atmosphere_reproduces_its_defining_boundary_values():
    n86 = atm.number_densities(86e3)
    assert n86["O"] == pytest.approx(8.6e16, rel=1e-12)
    assert n86["N2"] == pytest.approx(1.129794e20, rel=1e-12)
    assert n86["H"] == 0.0
    assert atm.number_densities(500e3)["H"] == pytest.approx(8.0e10, rel=1e-9)
    top = atm.standard_atmosphere(1000e3)
    assert top.temperature_K == pytest.approx(1000.0, abs=1e-3)


def test_lower_and_upper_models_join_at_86_km():
    below = atm.standard_atmosphere(86e3 - 1e-6)
    above = atm.standard_atmosphere(86e3)
    for b, a in zip(below, above, strict=True):
        assert _relative_error(a, b) < 2e-5


def test_standard_atmosphere_shapes_and_range():
    scalar = atm.standard_atmosphere(5e3)
    assert all(isinstance(v, float) for v in scalar)
    grid = np.array([[0.0, 50e3], [100e3, 900e3]])
    state = atm.standard_atmosphere(grid)
    assert all(v.shape == grid.shape for v in state)
    assert state.density_kg_m3[1, 0] == pytest.approx(atm.standard_atmosphere(100e3)[2])
    for bad in (-5001.0, 1000.001e3, math.nan):
        with pytest.raises(ValueError):
            atm.standard_atmosphere(bad)


def test_profiles_are_monotonic_where_the_standard_says():
    z = np.linspace(-5e3, 1000e3, 20001)
    state = atm.standard_atmosphere(z)
    assert np.all(np.diff(state.pressure_Pa) < 0.0)
    assert np.all(np.diff(state.density_kg_m3) < 0.0)
    assert np.all(np.isfinite(state.speed_of_sound_m_s))


# --- AtmosphereTable -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def table():
    return atm.default_table()


def test_table_agrees_with_exact_model_at_random_altitudes(table):
    rng = np.random.default_rng(20240611)
    altitude = rng.uniform(0.0, 1000e3, 3000)
    exact = atm.standard_atmosphere(altitude)
    looked_up = np.array([table.at(float(h)) for h in altitude])
    for k in range(4):
        assert np.max(np.abs(looked_up[:, k] / exact[k] - 1.0)) < 1e-4, exact._fields[k]


def test_table_returns_plain_floats_and_hits_nodes_exactly(table):
    values = table.at(11e3)
    assert type(values) is tuple and all(type(v) is float for v in values)
    exact = atm.standard_atmosphere(11e3)
    assert values == pytest.approx(tuple(exact), rel=1e-12)


def test_table_never_fails_outside_the_standard(table):
    bottom = table.at(-5e3)
    assert table.at(-50e3) == bottom
    top = table.at(1000e3)
    above = table.at(1100e3)
    assert above[0] == top[0] and above[3] == top[3]
    assert above[2] == pytest.approx(
        top[2] * math.exp(-100e3 / table.top_density_scale_height_m), rel=1e-12
    )
    assert above[1] < top[1]
    assert 100e3 < table.top_density_scale_height_m < 1000e3


def test_default_table_is_cached_and_the_table_pickles(table):
    assert atm.default_table() is table
    copy = pickle.loads(pickle.dumps(table))
    assert copy.at(123456.7) == table.at(123456.7)
