"""The onboard filters' health monitor (lvnav/navigation/filter_health.py).

References: the chi-square quantiles of the window's NIS sum (scipy.stats.chi2), and the
monitor's documented rules (ceilings, runs of bad epochs), on hand-made epochs.
"""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from lvnav.navigation.filter_health import ALARMS, HealthMonitor, alarm_names


def _feed(m, h, n, nis, dof=10.0, t0=0.0, offered=5, accepted=5):
    for k in range(n):
        m.epoch(h, t0 + k, nis, dof, offered, accepted)


def test_the_window_nis_against_its_chi_square_bounds():
    """Reference: chi2.ppf of the window's 100 dof at 0.0005 and 0.9995 (59.9, 153.2 for
    nis_probability 0.999): ten epochs of NIS 10 for 10 dof pass; one epoch of 80 in the window
    (170 in all) raises nis_high, which clears when that epoch leaves the window, its first
    time kept; a window of NIS 5 per epoch (50) raises nis_low only when asked to."""
    m = HealthMonitor(nis_window_epochs=10, nis_probability=0.999)
    low, high = m.nis_bounds(100.0)
    assert (low, high) == pytest.approx((chi2.ppf(0.0005, 100), chi2.ppf(0.9995, 100)))
    h = m.initial()
    _feed(m, h, 10, 10.0)
    assert m.active(h) == 0.0
    m.epoch(h, 10.0, 80.0, 10.0, 5, 5)
    assert alarm_names(m.active(h)) == ["nis_high"]
    _feed(m, h, 9, 10.0, t0=11.0)
    assert alarm_names(m.active(h)) == ["nis_high"]  # still in the window
    m.epoch(h, 20.0, 10.0, 10.0, 5, 5)
    assert m.active(h) == 0.0
    assert m.first_times(h)[ALARMS.index("nis_high")] == 10.0
    h = m.initial()
    _feed(m, h, 10, 5.0)
    assert m.active(h) == 0.0
    strict = HealthMonitor(nis_window_epochs=10, nis_probability=0.999, nis_low_alarm=True)
    h = strict.initial()
    _feed(strict, h, 10, 5.0)
    assert alarm_names(strict.active(h)) == ["nis_low"]


def test_not_testing_the_window_before_it_is_full():
    m = HealthMonitor(nis_window_epochs=10)
    h = m.initial()
    _feed(m, h, 9, 100.0)  # 900 for 90 dof, but only nine epochs
    assert "nis_high" not in alarm_names(m.active(h))


def test_divergence_after_a_run_of_rejected_epochs():
    """Five epochs in a row with every measurement rejected (divergence_epochs 5): the alarm
    at the fifth, not the fourth; an epoch without measurements offered (an outage) neither
    counts nor breaks the run; an accepted epoch clears it, its first time kept."""
    m = HealthMonitor(divergence_epochs=5)
    h = m.initial()
    _feed(m, h, 2, 10.0)
    _feed(m, h, 4, 0.0, t0=2.0, accepted=0)
    assert m.active(h) == 0.0
    m.epoch(h, 6.0, 0.0, 0.0, 0, 0)  # nothing offered
    assert m.active(h) == 0.0
    m.epoch(h, 7.0, 0.0, 0.0, 5, 0)
    assert alarm_names(m.active(h)) == ["divergence"]
    m.epoch(h, 8.0, 10.0, 10.0, 5, 5)
    assert m.active(h) == 0.0
    assert m.first_times(h)[ALARMS.index("divergence")] == 7.0


def test_the_covariance_bounds():
    """A negative or non-finite diagonal, or a position (velocity) sigma above its ceiling,
    raises ``covariance``; a healthy covariance clears it; the first time is kept."""
    m = HealthMonitor(max_position_sigma_m=100.0, max_velocity_sigma_m_s=1.0)
    h = m.initial()
    P = np.diag([25.0] * 3 + [0.25] * 3 + [1e-6] * 3)
    m.covariance(h, 0.0, P, P[:6, :6])
    assert m.active(h) == 0.0
    for t, bad in enumerate([P - np.diag([0.0] * 8 + [2e-6]), P * np.nan,
                             P + np.diag([0.0, 1e4 + 1.0] + [0.0] * 7),
                             P + np.diag([0.0] * 4 + [1.0] + [0.0] * 4)], start=1):
        m.covariance(h, float(t), bad, bad[:6, :6])
        assert alarm_names(m.active(h)) == ["covariance"], t
    m.covariance(h, 9.0, P, P[:6, :6])
    assert m.active(h) == 0.0
    assert m.first_times(h)[ALARMS.index("covariance")] == 1.0
    assert math.isinf(m.first_times(h)[ALARMS.index("divergence")])


def test_inconsistent_epochs_raise_nis_high_not_divergence():
    """Epochs used with a NIS far above its bound (40 on 10 dof, chi2.ppf(0.9995, 10) = 31.4)
    raise nis_high, however many in a row, never divergence: a filter whose models are too
    optimistic is not one that has parted from its measurements; an epoch whose measurements
    are all rejected counts towards divergence, and so does one used with a NIS beyond
    divergence_nis_factor (10) times its bound."""
    m = HealthMonitor(divergence_epochs=5)
    h = m.initial()
    _feed(m, h, 10, 10.0)
    _feed(m, h, 20, 40.0, t0=10.0)
    assert alarm_names(m.active(h)) == ["nis_high"]
    for k in range(5):
        m.epoch(h, 30.0 + k, 0.0, 0.0, 5, 0)
    assert "divergence" in alarm_names(m.active(h))
    # an epoch used with a NIS beyond 10 times its bound (314 for 10 dof) counts too
    m = HealthMonitor(divergence_epochs=5)
    h = m.initial()
    _feed(m, h, 10, 10.0)
    _feed(m, h, 4, 400.0, t0=10.0)
    assert "divergence" not in alarm_names(m.active(h))
    m.epoch(h, 14.0, 400.0, 10.0, 5, 5)
    assert "divergence" in alarm_names(m.active(h))
