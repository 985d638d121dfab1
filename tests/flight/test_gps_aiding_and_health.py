"""What a run reports of its filters' GPS aiding and health, and the receiver's gate on a
flight (issue 18, points 2 and 7, and the filters' health on board).

Short VV01 flights (seed 1, from lift-off, tens of seconds at most; each flown once per
session). References: the fault timeline itself (what the filters were given), the filters'
own counts and covariances, and the navigation error against the truth.
"""

import functools
import types

import numpy as np
import pytest
from conftest import REFERENCE
from scipy.stats import chi2

from lvnav.cli import main, summary_warnings
from lvnav.messages import NAVIGATION_ERROR as NE
from lvnav.navigation.gps_solution_L import GPS_STATUS as GS
from lvnav.navigation.integrated import FILTER_STATUS as FS
from lvnav.scenario import load_scenario
from lvnav.simulation import aiding_summary, run, summary

SHORT = ["simulation.extend_past_injection=false", "simulation.ins_alone_beside=false"]
NO_GPS = "gps.faults=[{kind: outage, start_s: -1000, end_s: 100000}]"
STEP = "gps.faults=[{kind: pseudorange_step, start_s: 5, end_s: 10, step_m: 1.0e6}]"


@functools.cache
def _flight(*overrides):
    """(summary, navigation error, filter status, GPS status, the receiver's error)."""
    r = run(load_scenario(REFERENCE, [*SHORT, *overrides], seed=1))
    return summary(r), r.navigation_error, r.filter_status, r.gps_status, r.gps_error


# --- point 2: a flight without GPS does not pass for GPS-aided -------------------------------


def _fake_run(aided_s, t_end, fixes):
    """A RunResult's fields that aiding_summary reads: a tight filter's status to t_end
    with aided_s of aiding, and the receiver's epochs (a fix at the first ``fixes``)."""
    fs = np.zeros((2 * t_end + 1, FS.size))
    fs[:, FS.index("t")] = np.arange(2 * t_end + 1) * 0.5
    fs[-1, FS.index("aided_s")] = aided_s
    gs = np.zeros((t_end + 1, GS.size))
    gs[:, GS.index("t")] = np.arange(t_end + 1)
    gs[:fixes, GS.index("valid")] = 1.0
    scenario = load_scenario(REFERENCE, ["integration=tight"])
    return types.SimpleNamespace(scenario=scenario, filter_status=fs, gps_status=gs,
                                 built=types.SimpleNamespace(systems={"GpsNavigator": None}))


def test_aiding_is_the_time_with_accepted_measurements_and_warns_below_the_share():
    """Reference: the status's own counts. 100 s of a 1 Hz flight (101 epochs): aided for
    0 s (never), 30 s (30 %, under the default 0.5) and 90 s (89 %): a warning for the
    first two, none for the third; the receiver's share from its epochs with a fix."""
    never = aiding_summary(_fake_run(0.0, 100, 0))
    assert never["integration"]["aided_s"] == 0.0
    assert "never" in never["integration"]["warning"]
    assert "never" in never["receiver"]["warning"]
    some = aiding_summary(_fake_run(30.0, 100, 30))["integration"]
    assert some["aided_fraction"] == pytest.approx(30.0 / 101.0)
    assert "min_aided_fraction 0.5" in some["warning"]
    most = aiding_summary(_fake_run(90.0, 100, 95))
    assert most["integration"]["warning"] is None and most["receiver"]["warning"] is None
    assert most["receiver"]["aided_s"] == 95.0


@pytest.mark.slow
def test_a_flight_without_gps_says_so(tmp_path, capsys):
    """Issue 18 (2): the tight scheme with a total outage reported itself as "sins + GPS"
    with no word that it never had a measurement. Reference: the fault (no satellite at any
    epoch): the summary's aiding is 0 s for both filters, with their warnings, on the
    console too; the same flight with GPS was aided at every epoch (no warning)."""
    s = _flight("integration=tight", "simulation.end_time_s=4", NO_GPS)[0]
    aiding = s["gps_aiding"]
    assert aiding["integration"]["aided_s"] == 0.0 and aiding["receiver"]["aided_s"] == 0.0
    assert len(summary_warnings(s)) == 2
    nominal = _flight("integration=tight", "simulation.end_time_s=4")[0]["gps_aiding"]
    assert nominal["integration"]["aided_fraction"] > 0.75
    assert nominal["integration"]["warning"] is None
    assert main(["run", str(REFERENCE), "-o", str(tmp_path / "out"), "--no-figures",
                 "--set", "integration=tight", "--set", "simulation.end_time_s=2",
                 *sum((["--set", o] for o in SHORT), []), "--set", NO_GPS]) == 0
    out, err = capsys.readouterr()
    assert "GPS aiding (integration filter, tight): measurements accepted in 0 s" in out
    assert "lvnav: warning: the tight integration filter never accepted a GPS" in err


# --- point 7: the receiver's gate on a flight ------------------------------------------------


@pytest.mark.slow
def test_the_loose_scheme_recovers_after_a_1e6_m_pseudorange_step():
    """Issue 18 (7): a 1e6 m step on the lowest PRN's pseudorange, 5-10 s, passed the
    receiver's filter (its NEES about 1e11, 1e5 m of error after the step) and the loose
    scheme still rejected every fix 10 s after it. Reference: the fault timeline and the
    receiver's and the loose filter's own counts. Now the receiver leaves that satellite out
    at each faulted epoch and its NEES stays under the 0.9999 quantile of 3 dof (21.1); the
    loose filter takes a fix at each epoch (none rejected), and its error 3-15 s after the
    step is within 1.5 times its largest before it."""
    s, ne, fs, gs, ge = _flight("integration=loose", "simulation.end_time_s=25", STEP)
    t_gs = gs[:, GS.index("t")]
    faulted = (t_gs >= 5.0) & (t_gs < 10.0)
    assert np.all(gs[faulted, GS.index("n_excluded")] == 1)
    assert np.all(gs[~faulted, GS.index("n_excluded")] == 0)
    assert np.max(ge[:, NE.index("nees_p")]) < chi2.ppf(0.9999, 3)
    assert fs[-1, FS.index("n_rejected_total")] == 0
    used = fs[:, FS.index("n_measurements_used")]
    t = fs[:, FS.index("t")]
    assert used[t <= 24.0][-1] - used[t <= 10.5][-1] >= 13  # a fix at every epoch after
    err = np.linalg.norm(ne[:, NE.dp_L], axis=1)
    t_ne = ne[:, NE.index("t")]
    before = err[(t_ne >= 1.0) & (t_ne < 5.0)].max()
    after = err[(t_ne >= 13.0) & (t_ne <= 25.0)]
    assert np.all(after <= 1.5 * before), (before, after.max())
    assert s["filter_health"] == {"integration": [], "receiver": []}


# --- the filters' health on board ------------------------------------------------------------


@pytest.mark.slow
def test_health_alarms_of_a_diverging_loose_filter_and_an_ungated_receiver():
    """Reference: the fault timeline. The receiver's gate off (filter.receiver.
    gate_probability null) and the 1e6 m step at 5-10 s: the receiver's fixes are 1e5 m
    off, the loose filter rejects every one from 5 s, and its monitor raises divergence at
    the fifth rejected epoch (9 s); the receiver's NIS is far above its bound from the step
    (its divergence restarts it from least squares). A nominal flight raises no alarm."""
    s = _flight("integration=loose", "simulation.end_time_s=12", STEP,
                "filter.receiver.gate_probability=null")[0]
    loose = {a["kind"]: a["t_s"] for a in s["filter_health"]["integration"]}
    assert set(loose) == {"divergence"} and loose["divergence"] == pytest.approx(9.0, abs=0.5)
    receiver = {a["kind"]: a["t_s"] for a in s["filter_health"]["receiver"]}
    assert "divergence" in receiver and 5.0 <= receiver["divergence"] <= 10.0
    assert any("divergence alarm" in w for w in summary_warnings(s))
    nominal = _flight("integration=tight", "simulation.end_time_s=4")[0]
    assert nominal["filter_health"] == {"integration": [], "receiver": []}


@pytest.mark.slow
def test_the_covariance_ceiling_alarm():
    """Reference: the pad's prior, 10 m per axis, without GPS: with a 5 m ceiling
    (filter.health.max_position_sigma_m) the tight filter's covariance alarm is raised at
    its first covariance step (0.1 s after the start), and never with the default 10 km."""
    s = _flight("integration=tight", "simulation.end_time_s=4", NO_GPS,
                "filter.health.max_position_sigma_m=5")[0]
    (alarm,) = s["filter_health"]["integration"]
    assert alarm["kind"] == "covariance" and alarm["t_s"] <= 0.2
    assert _flight("integration=tight", "simulation.end_time_s=4",
                   NO_GPS)[0]["filter_health"]["integration"] == []
