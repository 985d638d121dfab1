"""Tests of lvnav.environment: the truth's density dispersion, wind, gusts and turbulence.

Validated: the statistics of the density dispersion and of the Dryden turbulence against their
closed forms; the wind conventions and the 1-cosine gust shape.
"""

import math
import pickle

import numpy as np
import pytest

from lvnav import environment as env

# --- DensityDispersion -----------------------------------------------------------------------


def test_density_dispersion_statistics():
    sigma, length = 0.1, 2000.0
    rng = np.random.default_rng(7)
    step = 250.0
    lag = round(length / step)
    deltas = np.array(
        [
            env.DensityDispersion.draw(rng, sigma, length, top_m=200e3, step_m=step).factor_array(
                np.arange(0.0, 200e3 + step / 2, step)
            )
            - 1.0
            for _ in range(300)
        ]
    )
    assert np.mean(deltas) == pytest.approx(0.0, abs=0.01)
    # Stationary from the first node: the variance is sigma^2 at the bottom as at the top.
    assert np.var(deltas) == pytest.approx(sigma**2, rel=0.05)
    assert np.var(deltas[:, 0]) == pytest.approx(sigma**2, rel=0.25)
    correlation = np.mean(deltas[:, :-lag] * deltas[:, lag:]) / np.var(deltas)
    assert correlation == pytest.approx(math.exp(-1.0), abs=0.03)


def test_density_dispersion_is_reproducible_clamped_and_scalar_matches_array():
    a = env.DensityDispersion.draw(np.random.default_rng(3), 0.05, 5e3)
    b = env.DensityDispersion.draw(np.random.default_rng(3), 0.05, 5e3)
    c = env.DensityDispersion.draw(np.random.default_rng(4), 0.05, 5e3)
    h = np.linspace(-1e3, 250e3, 777)
    assert np.array_equal(a.factor_array(h), b.factor_array(h))
    assert not np.array_equal(a.factor_array(h), c.factor_array(h))
    assert [a.factor(float(x)) for x in h] == pytest.approx(a.factor_array(h), abs=1e-15)
    wild = env.DensityDispersion.draw(np.random.default_rng(5), 2.0, 1e3)
    assert np.min(wild.factor_array(np.linspace(0.0, 200e3, 5001))) >= 0.2
    assert pickle.loads(pickle.dumps(a)).factor(12345.0) == a.factor(12345.0)
    assert env.DensityDispersion.nominal().factor(50e3) == 1.0
    with pytest.raises(TypeError):
        env.DensityDispersion.draw(42, 0.05, 5e3)


# --- Wind ------------------------------------------------------------------------------------


def test_mean_wind_meteorological_convention():
    from_north = env.MeanWindProfile([0.0], [10.0], [0.0])
    east, north, up = from_north.wind_enu(1e3)
    assert north == pytest.approx(-10.0) and east == pytest.approx(0.0, abs=1e-12)
    assert up == 0.0
    from_west = env.MeanWindProfile([0.0], [10.0], [270.0])
    assert from_west.wind_enu(0.0)[0] == pytest.approx(10.0)


def test_mean_wind_interpolates_components_and_is_constant_beyond_the_table():
    profile = env.MeanWindProfile([0.0, 1000.0], [10.0, 10.0], [0.0, 90.0])
    # Halfway: the mean of (0, -10) and (-10, 0), not a 10 m/s wind from 45 deg.
    assert profile.wind_enu(500.0) == pytest.approx((-5.0, -5.0, 0.0))
    assert profile.wind_enu(-100.0) == pytest.approx((0.0, -10.0, 0.0), abs=1e-12)
    assert profile.wind_enu(5e3) == pytest.approx((-10.0, 0.0, 0.0), abs=1e-12)
    h = np.linspace(-500.0, 1500.0, 41)
    array = profile.wind_enu_array(h)
    assert array.shape == (41, 3)
    assert np.allclose(array, [profile.wind_enu(float(x)) for x in h], atol=1e-12)


def test_mean_wind_rejects_bad_tables():
    with pytest.raises(ValueError, match="strictly increasing"):
        env.MeanWindProfile([0.0, 1000.0, 1000.0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        env.MeanWindProfile([0.0, 2000.0, 1000.0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="equal lengths"):
        env.MeanWindProfile([0.0, 1000.0], [1.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="non-negative"):
        env.MeanWindProfile([0.0], [-1.0], [0.0])


def test_discrete_gust_shape():
    gust = env.DiscreteGust(start_altitude_m=5000.0, length_m=400.0, amplitude_m_s=8.0,
                            direction_from_deg=90.0)  # fmt: skip
    assert gust.speed(5200.0) == pytest.approx(8.0)  # peak at h0 + d_m
    assert gust.speed(5000.0) == 0.0 and gust.speed(5400.0) == 0.0
    assert gust.speed(4000.0) == 0.0 and gust.speed(6000.0) == 0.0
    assert gust.speed(5100.0) == pytest.approx(4.0)  # (A/2)(1 - cos(pi/2))
    # Continuous, with a continuous slope, at both ends.
    eps = 1e-3
    assert gust.speed(5000.0 + eps) < 1e-9 and gust.speed(5400.0 - eps) < 1e-9
    east, north, up = gust.wind_enu(5200.0)
    assert east == pytest.approx(-8.0) and north == pytest.approx(0.0, abs=1e-12) and up == 0.0
    h = np.linspace(4900.0, 5500.0, 61)
    assert np.allclose(gust.wind_enu_array(h), [gust.wind_enu(float(x)) for x in h])


def test_dryden_lateral_discretization_has_the_dryden_autocorrelation():
    length, step = 300.0, 10.0
    transition, noise, stationary, output = env._dryden_lateral_model(length, step)
    assert output @ stationary @ output == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.linalg.eigvalsh(noise) > 0.0)
    power = np.eye(2)
    for k in range(200):
        xi = k * step
        expected = (1.0 - xi / (2.0 * length)) * math.exp(-xi / length)
        assert output @ power @ stationary @ output == pytest.approx(expected, abs=1e-12)
        power = transition @ power


@pytest.fixture(scope="module")
def turbulence():
    return env.DrydenTurbulence.draw(
        np.random.default_rng(11), 2.0, 3.0, 1.5, 100.0, 120.0, 80.0, top_m=400e3, step_m=10.0
    )


def test_dryden_turbulence_statistics(turbulence):
    altitude = np.arange(0.0, 0.9 * 400e3, 10.0)  # below the fade-out
    east, north, up = turbulence.wind_enu_array(altitude).T  # u east, v north, w up
    for component, sigma in ((east, 2.0), (north, 3.0), (up, 1.5)):
        assert np.var(component) == pytest.approx(sigma**2, rel=0.10)
    lag = 10  # L_u / step
    correlation = np.mean(east[:-lag] * east[lag:]) / np.mean(east * east)
    assert correlation == pytest.approx(math.exp(-1.0), abs=0.04)


def test_dryden_turbulence_top_fade_reproducibility_and_axes(turbulence):
    assert turbulence.wind_enu(400e3) == (0.0, 0.0, 0.0)
    assert turbulence.wind_enu(500e3) == (0.0, 0.0, 0.0)
    near_top = np.abs(turbulence.wind_enu_array(np.linspace(399.5e3, 400e3, 51)))
    assert np.max(near_top) < 0.01
    h = np.linspace(0.0, 1e3, 333)
    scalar = [turbulence.wind_enu(float(x)) for x in h]
    assert np.allclose(scalar, turbulence.wind_enu_array(h), atol=1e-12)
    args = (1.0, 1.0, 1.0, 200.0, 200.0, 200.0, 10e3)
    a = env.DrydenTurbulence.draw(np.random.default_rng(1), *args)
    b = env.DrydenTurbulence.draw(np.random.default_rng(1), *args)
    north_u = env.DrydenTurbulence.draw(np.random.default_rng(1), *args, u_azimuth_deg=0.0)
    assert np.array_equal(a.wind_enu_array(h), b.wind_enu_array(h))
    # Turning the u axis from east to north sends u to north and v to west.
    rotated = north_u.wind_enu_array(h)
    assert np.allclose(rotated[:, 1], a.wind_enu_array(h)[:, 0])
    assert np.allclose(rotated[:, 0], -a.wind_enu_array(h)[:, 1])


def test_wind_model_sums_its_parts_and_pickles(turbulence):
    mean = env.MeanWindProfile([0.0, 10e3, 20e3], [5.0, 30.0, 10.0], [270.0, 250.0, 240.0])
    gusts = [env.DiscreteGust(8e3, 500.0, 9.0, 200.0), env.DiscreteGust(8.1e3, 300.0, 4.0, 10.0)]
    wind = env.WindModel(mean, gusts, turbulence)
    h = np.linspace(-100.0, 30e3, 1201)
    expected = mean.wind_enu_array(h) + turbulence.wind_enu_array(h)
    for gust in gusts:
        expected += gust.wind_enu_array(h)
    assert np.allclose(wind.wind_enu_array(h), expected, atol=1e-12)
    scalar = [wind.wind_enu(float(x), t_s=3.0) for x in h]
    assert np.allclose(scalar, expected, atol=1e-12)
    assert all(type(v) is float for v in wind.wind_enu(8.2e3))
    copy = pickle.loads(pickle.dumps(wind))
    assert copy.wind_enu(8.2e3) == wind.wind_enu(8.2e3)
    assert env.WindModel.calm().wind_enu(5e3) == (0.0, 0.0, 0.0)
    assert np.array_equal(env.WindModel.calm().wind_enu_array(h), np.zeros((h.size, 3)))
