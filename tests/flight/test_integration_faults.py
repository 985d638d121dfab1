"""The integration schemes on VV01 under a degraded sky and a satellite fault (slow).

One flight per scheme (seed 1, default grades, the 1 Hz receiver) with three scripted faults
on the receiver's epochs (``gps.faults``, applied to the receiver's own solution too):

- 130-190 s, in the 2nd stage's burn: at most three satellites;
- 240-270 s, in the 3rd stage's burn: a total outage;
- 300-330 s: a 100 m step on the pseudorange of the lowest PRN tracked.

References: the filter's own 1-sigma per axis logged with the error (the navigation error is
the navigated minus the plant's true state at the solution's time of validity), the epoch and
rejection counts of the filter's status, the receiver's exclusions (its ``gps_status``), and
the fault timeline itself.
"""

import functools

import numpy as np
import pytest
from conftest import REFERENCE

from lvnav.messages import NAVIGATION_ERROR as NE
from lvnav.navigation.gps_solution_L import GPS_STATUS as GS
from lvnav.navigation.integrated import FILTER_STATUS as FS
from lvnav.scenario import load_scenario
from lvnav.simulation import run

pytestmark = pytest.mark.slow  # every test here flies a reference diagram

FAULTS = ("gps.faults=[{kind: satellite_limit, start_s: 130, end_s: 190, max_satellites: 3},"
          " {kind: outage, start_s: 240, end_s: 270},"
          " {kind: pseudorange_step, start_s: 300, end_s: 330, step_m: 100}]")
FLIGHT = ["simulation.end_time_s=335", "simulation.extend_past_injection=false",
          "simulation.ins_alone_beside=false", FAULTS]


GATED = ["tight", "loose", "loose_aggressive"]  # the uncoupled scheme has no filter or gate


@functools.cache
def _flight(scheme):
    r = run(load_scenario(REFERENCE, [f"integration={scheme}", *FLIGHT], seed=1))
    return scheme, r.navigation_error, r.filter_status, r.gps_status


def _rows(ne, t0, t1):
    t = ne[:, NE.index("t")]
    return ne[(t >= t0) & (t <= t1)]


def _sigma_ratio(ne, t0, t1):
    """The largest |error| / sigma of any position axis over [t0, t1]."""
    rows = _rows(ne, t0, t1)
    return float(np.max(np.abs(rows[:, NE.dp_L]) / rows[:, NE.sigma_p_L]))


def _status_at(fs, t):
    return fs[np.searchsorted(fs[:, FS.index("t")], t)]


def _three_satellites_tight_stays_within_3_sigma_loose_coasts_and_recovers(scheme, ne, fs):
    epochs = [_status_at(fs, t)[FS.index("n_epochs")] for t in (131.5, 189.5, 195.5)]
    if scheme == "tight":
        assert _sigma_ratio(ne, 130.0, 200.0) <= 3.0
        # it keeps using the three satellites' ranges and rates
        assert epochs[1] - epochs[0] >= 57
    else:
        assert epochs[1] == epochs[0]  # no fix from three satellites: the INS coasts
        assert epochs[2] - epochs[1] >= 4  # fixes again once four or more return
        assert _sigma_ratio(ne, 130.0, 190.0) <= 3.0
        assert _sigma_ratio(ne, 195.0, 235.0) <= 3.0


def _a_30_s_outage_stays_within_3_sigma_and_recovers_within_10_s(ne):
    assert _sigma_ratio(ne, 240.0, 280.0) <= 3.0
    before = _rows(ne, 238.0, 239.5)[-1]
    after = _rows(ne, 279.5, 280.0)[-1]  # 10 s after the first epoch back
    assert np.linalg.norm(after[NE.sigma_p_L]) < 2.0 * np.linalg.norm(before[NE.sigma_p_L])
    assert np.linalg.norm(after[NE.dp_L]) < 3.0 * np.linalg.norm(after[NE.sigma_p_L])


def _a_100_m_pseudorange_step_is_gated_within_two_epochs_without_a_jump(scheme, ne, fs, gs):
    """tight: its own gate rejects the stepped range; the loose schemes: the receiver's gate
    leaves the satellite out of the fix they take (issue 18), so their filter never sees it."""
    if scheme == "tight":
        rejected = [_status_at(fs, t)[FS.index("n_rejected_total")] for t in (299.5, 301.5)]
        assert rejected[1] > rejected[0]  # at the fault's first or second epoch
    else:
        t = gs[:, GS.index("t")]
        excluded = gs[(t >= 300.0) & (t < 302.0), GS.index("n_excluded")]
        assert np.any(excluded >= 1)  # at the fault's first or second epoch
    rows = _rows(ne, 299.0, 330.0)
    jump = np.abs(np.diff(rows[:, NE.dp_L], axis=0))
    assert np.all(jump <= 3.0 * rows[1:, NE.sigma_p_L])
    assert _sigma_ratio(ne, 300.0, 330.0) <= 3.0


@pytest.mark.parametrize("scheme", [*GATED, "uncoupled"])
def test_each_scheme_through_the_scripted_faults(scheme):
    """One flight per scheme through the three faults (each scheme flown once, whatever the
    test workers): three satellites 130-190 s, a 30 s outage 240-270 s, a 100 m pseudorange
    step 300-330 s."""
    scheme, ne, fs, gs = _flight(scheme)
    _a_30_s_outage_stays_within_3_sigma_and_recovers_within_10_s(ne)
    if scheme in GATED:
        _three_satellites_tight_stays_within_3_sigma_loose_coasts_and_recovers(scheme, ne, fs)
        _a_100_m_pseudorange_step_is_gated_within_two_epochs_without_a_jump(scheme, ne, fs, gs)
