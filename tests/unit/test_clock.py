"""The onboard clock: ticks, periods and coinciding sample instants.

References: integer arithmetic (clock_hz / rate_hz ticks); IEEE 754 double rounding
(DESIGN section 10: 3 * 0.1 != 0.3, so k * period instants of 0.01 s and 0.1 s periods
do not all coincide).
"""

import math

import pytest

from lvnav.clock import coincident_instants, period_s, ticks_per_sample


@pytest.mark.parametrize("rate, ticks", [(100.0, 1), (50.0, 2), (25.0, 4), (20.0, 5),
                                         (10.0, 10), (1.0, 100), (0.5, 200)])
def test_ticks_per_sample(rate, ticks):
    """Reference: hand division, 100 Hz / rate."""
    assert ticks_per_sample(100.0, rate) == ticks
    assert isinstance(ticks_per_sample(100.0, rate), int)


def test_period_is_ticks_over_clock():
    """Reference: definition period = ticks / clock_hz, bitwise."""
    assert period_s(100.0, 100.0) == 1 / 100
    assert period_s(100.0, 50.0) == 2 / 100
    assert period_s(100.0, 10.0) == 10 / 100
    assert period_s(100.0, 1.0) == 1.0
    assert period_s(400.0, 100.0) == 0.01


@pytest.mark.parametrize("rate", [7.0, 300.0, 150.0, 0.0, -10.0, math.nan, math.inf, 33.0])
def test_unrealisable_rates_rejected(rate):
    """Reference: 100 / 7, 100 / 300, 100 / 150 and 100 / 33 are not whole numbers; zero,
    negative, NaN and infinite rates are not rates."""
    with pytest.raises(ValueError):
        ticks_per_sample(100.0, rate)
    with pytest.raises(ValueError):
        period_s(100.0, rate)


@pytest.mark.parametrize("clock_hz", [0.0, -100.0, math.nan, math.inf])
def test_bad_clock_rejected(clock_hz):
    """Reference: a clock frequency must be positive and finite."""
    with pytest.raises(ValueError):
        ticks_per_sample(clock_hz, 10.0)


@pytest.mark.parametrize("rate", [50.0, 1.0])
def test_coincident_instants_power_of_two_and_one_second(rate):
    """Reference: 0.02 = 2 * 0.01 exactly in binary (a power-of-two scaling), and
    100 m * fl(0.01) rounds to m (fl(0.01) is 0.01 (1 + 2.1e-17), under half an ulp)."""
    fast = period_s(100.0, 100.0)
    slow = period_s(100.0, rate)
    assert coincident_instants(fast, slow, 10**5)


def test_coincident_instants_false_for_100_and_10_hz():
    """Reference: IEEE 754 doubles: 30 * 0.01 = 0.3 but 3 * 0.1 = 0.30000000000000004.
    So a builder cannot declare Drake periods of 0.01 s and 0.1 s and expect the 10 Hz
    instants to fall on 100 Hz instants; consumers must count base ticks instead."""
    fast, slow = period_s(100.0, 100.0), period_s(100.0, 10.0)
    assert 30 * fast != 3 * slow
    assert not coincident_instants(fast, slow, 10**5)
    assert not coincident_instants(0.01, 0.1, 3)
    assert coincident_instants(0.01, 0.1, 2)  # m = 1, 2 happen to agree


def test_coincident_instants_non_multiple_rejected():
    """Reference: 0.015 / 0.01 = 1.5 and 0.01 / 0.1 = 0.1 are not whole numbers."""
    with pytest.raises(ValueError):
        coincident_instants(0.01, 0.015, 10)
    with pytest.raises(ValueError):
        coincident_instants(0.1, 0.01, 10)


@pytest.mark.parametrize("period_b", [0.0, -0.01])
def test_coincident_instants_rejects_non_positive_multiple(period_b):
    """Reference: the documented contract, period_b_s must be a whole (positive) multiple of
    period_a_s; 0 and -1 times a period are not sample periods."""
    with pytest.raises(ValueError):
        coincident_instants(0.01, period_b, 5)
