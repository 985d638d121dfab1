"""Allan deviation and the noise terms read from it.

References: IEEE Std 952-1997 Annex C closed forms: white rate noise sigma(tau) = N / sqrt(tau);
flicker (bias instability) floor sigma = sqrt(2 ln 2 / pi) B = 0.664 B; first-order Markov
sigma^2(tau) = (q T^2 / tau)[1 - T / (2 tau)(3 - 4 e^{-tau/T} + e^{-2 tau/T})], q = 2 sigma^2 / T.
Every series is generated here with its own seeded generator (independent of the IMU model).
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from lvnav.analysis.allan import (
    BIAS_INSTABILITY_FACTOR,
    AllanCurve,
    allan_deviation,
    bias_instability,
    log_spaced_taus,
    markov_allan_variance,
    random_walk_coefficient,
)

DT = 0.01  # s, 100 Hz
N_SAMPLES = 2**19  # 5243 s of data


def _white(rng, N, n=N_SAMPLES):
    """Rate samples of white noise with two-sided PSD N^2: per-sample sigma N / sqrt(dt)."""
    return N / math.sqrt(DT) * rng.standard_normal(n)


def _markov(rng, sigma, T, n=N_SAMPLES):
    """An exactly discretized first-order Markov rate, started stationary."""
    phi = math.exp(-DT / T)
    drive = math.sqrt(1.0 - phi * phi) * sigma * rng.standard_normal(n - 1)
    return lfilter([1.0], [1.0, -phi], np.concatenate([[sigma * rng.standard_normal()], drive]))


def _flicker(rng, B, n=N_SAMPLES):
    """Flicker rate noise with two-sided PSD B^2 / (2 pi f), shaped in the frequency domain."""
    f = np.fft.rfftfreq(n, DT)
    gain = np.zeros_like(f)
    gain[1:] = np.sqrt(B * B / (2.0 * math.pi * f[1:] * DT))  # unit white noise has PSD dt
    return np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * gain, n)


def test_allan_of_a_constant_and_a_ramp():
    """Reference: definition. A constant rate has zero Allan deviation; a rate ramp
    Omega = a t has sigma(tau) = a tau / sqrt(2)."""
    t = np.arange(10_000) * DT
    taus = [0.01, 0.1, 1.0, 10.0]
    assert np.allclose(allan_deviation(np.full_like(t, 3.0), DT, taus).adev, 0.0, atol=1e-12)
    curve = allan_deviation(0.2 * t, DT, taus)
    assert np.allclose(curve.adev, 0.2 * curve.tau_s / math.sqrt(2.0), rtol=1e-6)


def test_taus_are_whole_samples_and_fit_the_record():
    """Reference: definition (tau = m dt, 2 m < N); channels along axis 1 are independent."""
    rate = np.random.default_rng(0).standard_normal((1000, 3))
    curve = allan_deviation(rate, DT, [0.001, 0.013, 0.013, 2.0, 5.0, 6.0])
    # 0.001 and 0.013 s round to m = 1 (one kept); 5 and 6 s have 2 m >= N (dropped)
    assert np.allclose(curve.tau_s, [0.01, 2.0])
    assert curve.adev.shape == (2, 3)
    single = allan_deviation(rate[:, 1], DT, [0.01, 2.0])
    assert np.allclose(single.adev, curve.adev[:, 1])
    with pytest.raises(ValueError):
        allan_deviation(rate, DT, [10.0])


def test_white_noise_gives_its_random_walk_within_10_percent():
    """Reference: sigma_A(tau) = N / sqrt(tau) for white rate noise of PSD N^2; the slope
    -1/2 line read at tau = 1 s gives N (here an ARW of 0.05 deg/sqrt(h) in rad/sqrt(s))."""
    N = math.radians(0.05) / 60.0
    rate = _white(np.random.default_rng(11), N)
    curve = allan_deviation(rate, DT, log_spaced_taus(DT, rate.size))
    expected = N / np.sqrt(curve.tau_s)
    assert np.all(np.abs(curve.adev / expected - 1.0) < 0.10)
    assert random_walk_coefficient(curve) == pytest.approx(N, rel=0.10)
    assert random_walk_coefficient(curve, tau_range_s=(0.05, 5.0)) == pytest.approx(N, rel=0.05)


def test_markov_curve_matches_its_closed_form_within_10_percent():
    """Reference: the first-order Markov closed form (module docstring), sigma = 0.02 rad/s,
    T = 1 s, over tau from 10 dt to 30 T (the record is 5000 T: sampling and statistical
    errors stay below a few per cent there)."""
    sigma, T = 0.02, 1.0
    rate = _markov(np.random.default_rng(12), sigma, T)
    curve = allan_deviation(rate, DT, np.logspace(-1, math.log10(30.0), 25))
    expected = np.sqrt(markov_allan_variance(curve.tau_s, sigma, T))
    assert np.all(np.abs(curve.adev / expected - 1.0) < 0.10)
    # the hump: about 0.618 sigma near tau = 1.89 T (a property of the closed form)
    tau = np.logspace(-1, 2, 3001)
    closed = np.sqrt(markov_allan_variance(tau, sigma, T))
    assert closed.max() / sigma == pytest.approx(0.6178, abs=2e-3)
    assert tau[np.argmax(closed)] / T == pytest.approx(1.89, abs=0.02)


def test_markov_closed_form_limits():
    """Reference: the closed form's limits: q tau / 3 for tau << T (rate random walk),
    q T^2 / tau for tau >> T (white noise of the same low-frequency intensity 2 sigma^2 T)."""
    sigma, T = 0.3, 50.0
    q = 2.0 * sigma**2 / T
    assert markov_allan_variance(1e-2, sigma, T) == pytest.approx(q * 1e-2 / 3.0, rel=1e-3)
    assert markov_allan_variance(1e6, sigma, T) == pytest.approx(q * T * T / 1e6, rel=1e-3)


def test_flicker_floor_gives_the_bias_instability_within_10_percent():
    """Reference: the flicker floor 0.664 B (IEEE Std 952), with white noise on top (the
    white-noise-plus-bias-instability case): B read as min / 0.664 within 10 %, and the ARW
    still read from the short-tau slope. Cluster times up to 1 % of the record (the generated
    flicker noise has no power below 1 / record, which lowers the curve beyond that)."""
    B, N = 1e-3, 5e-4
    rng = np.random.default_rng(13)
    rate = _flicker(rng, B) + _white(rng, N)
    curve = allan_deviation(rate, DT, log_spaced_taus(DT, rate.size, max_fraction=0.01))
    b, tau_min = bias_instability(curve)
    assert b == pytest.approx(B, rel=0.10)
    assert tau_min > 1.0  # on the floor, past the white-noise slope
    assert random_walk_coefficient(curve) == pytest.approx(N, rel=0.10)


def test_white_plus_markov_bottom_matches_the_closed_form_within_10_percent():
    """Reference: the closed form of white noise plus a first-order Markov drift (the sum of
    the two Allan variances); its first minimum / 0.664, and the simulated curve's, agree within
    10 %. N = 5e-4 rad/sqrt(s), sigma = 0.01 rad/s, T = 10 s (the bottom near 0.2 s)."""
    N, sigma, T = 5e-4, 0.01, 10.0
    rng = np.random.default_rng(14)
    rate = _white(rng, N) + _markov(rng, sigma, T)
    curve = allan_deviation(rate, DT, log_spaced_taus(DT, rate.size))
    tau = np.logspace(-2, 2.5, 4000)
    closed = AllanCurve(tau, np.sqrt(N * N / tau + markov_allan_variance(tau, sigma, T)))
    expected_b, expected_tau = bias_instability(closed)
    b, tau_min = bias_instability(curve)
    assert b == pytest.approx(expected_b, rel=0.10)
    assert tau_min == pytest.approx(expected_tau, rel=0.5)
    assert expected_tau < 1.0  # the first minimum, not the falling tail far beyond T
    assert random_walk_coefficient(curve) == pytest.approx(N, rel=0.10)


def test_bias_instability_factor():
    """Reference: sqrt(2 ln 2 / pi) = 0.6643 (IEEE Std 952)."""
    assert BIAS_INSTABILITY_FACTOR == pytest.approx(0.6643, abs=1e-4)
