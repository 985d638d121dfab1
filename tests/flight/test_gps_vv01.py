"""GPS along the VV01 trajectory: visibility, tracking and the receiver's own solution.

References: an independent occultation check (the segment receiver -> satellite against a
sphere of the Earth's polar radius: a segment that meets it is certainly hidden, whatever the
ellipsoid and the grazing margin do); the receiver's own covariance for its solution error.
"""

import numpy as np
import pytest
from conftest import REFERENCE

from lvnav import messages as msg
from lvnav.earth import A_M, F
from lvnav.scenario import load_scenario
from lvnav.simulation import gps_visibility, run, summary

pytestmark = pytest.mark.slow  # every test here flies a reference diagram

POLAR_RADIUS_M = A_M * (1.0 - F)


def _segment_meets_sphere(p0, p1, radius):
    """Whether the segment p0 -> p1 passes closer than radius to the origin (rows of p1)."""
    d = p1 - p0
    s = np.clip(-(d @ p0) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    closest = p0 + s[:, None] * d
    return np.linalg.norm(closest, axis=1) < radius


@pytest.fixture(scope="module")
def ascent():
    s = load_scenario(REFERENCE, ["navigation=perfect", "gps.enabled=true",
                                  "simulation.end_time_s=600",
                                  "simulation.extend_past_injection=false"])
    return run(s)


def test_no_satellite_hidden_by_the_earth_is_ever_tracked(ascent):
    vis = gps_visibility(ascent)
    model = ascent.built.systems["GpsConstellation"].model
    frame = ascent.built.frame
    ts = msg.TRUTH_STATE
    hidden_somewhere = 0
    for k, t in enumerate(vis.t_s):
        i = int(np.searchsorted(ascent.t_s, t))
        p_rx = frame.p_E_from_I(ascent.truth[i][ts.p_IB_I], t)
        sats = model.satellites_at(t)
        assert np.array_equal(sats.prn, vis.prn)
        hidden = _segment_meets_sphere(p_rx, sats.p_true_E, POLAR_RADIUS_M - 1.0)
        hidden_somewhere += int(hidden.sum())
        assert not np.any(vis.tracked[k] & hidden), t
        assert not np.any(vis.visible[k] & hidden), t
    assert hidden_somewhere > 10 * len(vis.t_s)  # the check had hidden satellites to catch
    assert np.all(vis.n_tracked <= vis.n_visible)
    assert np.all(vis.n_tracked <= ascent.scenario.gps.channels)
    assert vis.n_tracked.min() >= 4  # a fix all along the ascent, with the nominal 24


def test_the_receiver_s_own_solution_along_the_ascent(ascent):
    """The receiver's own filter has a solution at every epoch of the ascent, from at least
    four satellites, and is within metres and decimetres per second at the Z9 separation (the
    range errors are metre-level: ephemeris, clock, residual ionosphere, multipath, noise)."""
    s = summary(ascent)
    g = s["gps"]
    assert g["epochs_without_solution"] == 0
    assert g["min_satellites_ascent"] >= 4
    assert g["error"]["position_m"] < 15.0 and g["error"]["velocity_m_s"] < 0.5
    ne = msg.NAVIGATION_ERROR
    rows = ascent.gps_error
    assert np.all(rows[:, ne.index("valid")] == 1.0)
    assert len(rows) >= 590
