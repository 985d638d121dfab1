"""The random processes of the models: first-order Gauss-Markov and the receiver clock.

References: the exact discretization of the shaping filter (x_{k+1} = phi x_k + sqrt(1 - phi^2)
sigma w, phi = exp(-dt / T)) and its correlation K = sigma^2 exp(-|tau| / T) (seed paper,
section III); the Allan variance of the two-state clock sigma_y^2(tau) = h0 / (2 tau)
+ (2 pi^2 / 3) h-2 tau (Brown and Hwang, section 9.3) measured with lvnav.analysis.allan (IEEE
Std 952); the clock's process noise integrated numerically (scipy quad).
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from lvnav.analysis.allan import allan_deviation
from lvnav.models.processes import (
    OCXO,
    TCXO,
    GaussMarkov,
    ar1_filter,
    clock_process_noise,
    gauss_markov_discretization,
    gauss_markov_step,
    simulate_clock,
)

DT = 0.01  # s, the IMU's 100 Hz

# --- first-order Gauss-Markov -----------------------------------------------------------------


def test_gauss_markov_exact_discretization():
    """Reference: x_{k+1} = phi x_k + sqrt(1 - phi^2) sigma w, phi = exp(-dt / T); started
    stationary, its variance is sigma^2 and its correlation at lag tau is
    sigma^2 exp(-tau / T) (the paper's K); :meth:`sequence` equals repeated :meth:`step`."""
    gm = GaussMarkov(sigma=2.0, time_constant_s=0.5)
    assert gm.phi(0.5) == pytest.approx(math.exp(-1.0))
    assert gm.step(1.0, 0.0, 7.0) == 1.0  # no time, no change
    rng = np.random.default_rng(12)
    w = rng.standard_normal((2**18, 1))
    x = gm.sequence(DT, w, gm.stationary(rng, 1))[:, 0]
    loop = [x[0]]
    for k in range(100):
        loop.append(gm.step(loop[-1], DT, w[k, 0]))
    assert np.allclose(x[:101], loop, rtol=1e-12, atol=1e-12)
    assert x.var() == pytest.approx(4.0, rel=0.10)
    for lag in (10, 50, 100):  # tau = 0.1, 0.5, 1 s
        k_emp = np.mean(x[:-lag] * x[lag:])
        assert k_emp == pytest.approx(4.0 * math.exp(-lag * DT / 0.5), rel=0.10)
    with pytest.raises(ValueError):
        GaussMarkov(1.0, 0.0)


def test_one_discretization_for_floats_arrays_and_the_filter():
    """Reference: phi = exp(-dt / T) and 1 - phi^2 by hand; an array of correlation times gives
    element by element what each float gives; T = inf is a random constant (phi 1, no drive);
    the filter's form is Q = sigma^2 (1 - phi^2), the variance a sampler's step adds."""
    phi, fraction = gauss_markov_discretization(0.1, 30.0)
    assert isinstance(phi, float)
    assert phi == math.exp(-0.1 / 30.0)
    assert fraction == 1.0 - phi * phi
    T = np.array([30.0, 300.0, math.inf])
    phis, fractions = gauss_markov_discretization(0.1, T)
    for k, T_k in enumerate(T):
        assert (phis[k], fractions[k]) == gauss_markov_discretization(0.1, float(T_k))
    assert (phis[2], fractions[2]) == (1.0, 0.0)
    sigma = np.array([2.0, 0.5, 3.0])
    decay, Q = gauss_markov_step(0.1, T, sigma)
    assert np.array_equal(decay, phis)
    assert np.array_equal(Q, sigma**2 * fractions)
    gm = GaussMarkov(2.0, 30.0)
    assert gm.step(0.0, 0.1, 1.0) ** 2 == pytest.approx(Q[0], rel=1e-14)


def test_a_process_along_altitude_steps_in_metres():
    """Reference: the same discretization with a correlation length L and a step in metres,
    phi = exp(-step / L): the sequence's lag-one correlation."""
    gm = GaussMarkov(sigma=0.05, time_constant_s=5e3)
    rng = np.random.default_rng(3)
    x = gm.sequence(250.0, rng.standard_normal(200_000), gm.stationary(rng, ()))
    assert np.corrcoef(x[:-1], x[1:])[0, 1] == pytest.approx(math.exp(-250.0 / 5e3), abs=0.01)
    assert x.std() == pytest.approx(0.05, rel=0.05)


# --- the receiver clock -----------------------------------------------------------------------


@pytest.mark.parametrize("osc", [TCXO, OCXO], ids=lambda o: o.name)
def test_clock_allan_variance(osc):
    """Reference: sigma_y^2(tau) = h0 / (2 tau) + (2 pi^2 / 3) h-2 tau (Brown and Hwang 9.3),
    against the overlapping Allan variance (IEEE Std 952, lvnav.analysis.allan) of 400 000 s
    of simulated bias at 1 s: within 10 % at tau = 1 s and 100 s (white FM dominates the
    first, random-walk FM the second for the TCXO)."""
    x = simulate_clock(osc, 1.0, 400_000, np.random.default_rng(11))
    y = np.diff(x[:, 0]) / 1.0
    curve = allan_deviation(y, 1.0, [1.0, 100.0])
    assert curve.tau_s == pytest.approx([1.0, 100.0])
    assert curve.adev**2 == pytest.approx(osc.allan_variance(curve.tau_s), rel=0.10)


def test_clock_process_noise_is_the_integral():
    """Reference: Q = int_0^dt Phi(s) diag(S_f, S_g) Phi(s)^T ds, integrated numerically."""
    dt = 2.5
    s_f, s_g = TCXO.s_f, TCXO.s_g
    Q = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            Q[i, j] = quad(lambda s, i=i, j=j: (np.array([[1, s], [0, 1]])
                           @ np.diag([s_f, s_g]) @ np.array([[1, 0], [s, 1]]))[i, j], 0, dt)[0]
    assert clock_process_noise(TCXO.h0, TCXO.h_minus2, dt) == pytest.approx(Q, rel=1e-10)


@pytest.mark.parametrize("shape, axis", [((5000,), -1), ((3, 4000), -1), ((6000, 6), 0),
                                         ((2, 700, 3), 1), ((0, 3), 0)])
def test_ar1_filter_is_the_lfilter_recursion_bitwise(shape, axis):
    """Reference: scipy.signal.lfilter([1], [1, -phi]), the filter ar1_filter replaced: the
    same numbers to the last bit, for several phi, shapes and axes."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(7)
    for phi in (0.0, 0.5, 0.999999, math.exp(-0.01 / 300.0), -0.3):
        drive = rng.standard_normal(shape) * 10.0 ** rng.uniform(-8, 2)
        got = ar1_filter(phi, drive, axis=axis)
        want = lfilter([1.0], [1.0, -phi], drive, axis=axis)
        assert got.shape == want.shape
        assert np.array_equal(got, want)
