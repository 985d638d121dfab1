"""GPS visibility along a launch trajectory: Earth clearance, elevation, antenna mask, channels.

References: closed-form geometry (a line tangent to a circle at a known distance, the local
ENU axes of a geodetic point, a rotation of the body about a known axis), and an
independent line-of-sight check: points sampled along each receiver-satellite segment, their
heights computed with ``lvnav.frames.ecef_to_geodetic`` (Bowring), never with the tested
scaled-sphere closest approach. Satellites: brdc1820.10n (tests/data/gnss/README.md,
2010-07-01, PRN 1 excluded as the README advises).
"""

import math

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.earth import A_M, B_M
from lvnav.frames import (
    R_EN_enu,
    ecef_to_geodetic,
    geodetic_to_ecef,
    quat_from_axis_angle,
    quat_to_rotmat,
)
from lvnav.models.gnss import read_navigation_file
from lvnav.sensors.gps.receiver_model import AntennaPattern, ReceiverConfig, ReceiverModel
from lvnav.sensors.gps.trajectory_visibility import visibility_along_trajectory
from lvnav.sensors.gps.visibility import (
    VisibilityParameters,
    antenna_elevation,
    earth_clearance,
    elevation_azimuth,
    select_channels,
    track,
    visibility,
)
from lvnav.sensors.gps_constellation import GpsConstellationModel

KOUROU = (math.radians(5.236), math.radians(-52.775), 20.0)
EPOCH = (1590, 388800.0)  # 2010-07-01 12:00 GPST
R_NB_NOSE_UP = np.column_stack([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""B in ENU with X_B up (the vehicle on the pad), Y_B north, Z_B west."""


@pytest.fixture(scope="module")
def constellation():
    nav = read_navigation_file(gnss_path("brdc1820.10n"))
    return GpsConstellationModel(nav, *EPOCH, exclude_prns=(1,))


# --- Earth clearance --------------------------------------------------------------------


def _tangent_segment(perigee_radius, phi, before=3.0e6, after=2.5e7):
    """Receiver and satellite on a line of the equatorial plane tangent to the circle of
    radius perigee_radius at longitude phi: the closest approach to the centre is known."""
    q = perigee_radius * np.array([math.cos(phi), math.sin(phi), 0.0])
    t = np.array([-math.sin(phi), math.cos(phi), 0.0])
    return q - before * t, q + after * t


@pytest.mark.parametrize("perigee_height", [20e3, 80e3, 99e3, 101e3, 300e3])
def test_clearance_closed_form_equator(perigee_height):
    """Reference: closed form, a segment tangent at a known height in the equatorial plane,
    where the inflated ellipsoid is the circle of radius a + h_g."""
    rx, sat = _tangent_segment(A_M + perigee_height, 0.7)
    clear, h = earth_clearance(rx, sat[None, :], grazing_height_m=100e3)
    assert h[0] == pytest.approx(perigee_height, abs=1e-6)
    assert bool(clear[0]) == (perigee_height >= 100e3)
    clear0, _ = earth_clearance(rx, sat[None, :], grazing_height_m=0.0)
    assert clear0[0]


def test_clearance_over_the_pole():
    """Reference: closed form over the pole, height (b + h) scaled: the reported height is
    h_g + (h - h_g)(a + h_g)/(b + h_g), within 0.4 % of (h - h_g) of the true height."""
    h_p, g = 150e3, 100e3
    q = np.array([0.0, 0.0, B_M + h_p])
    rx, sat = q - 3e6 * np.array([1.0, 0, 0]), q + 2.5e7 * np.array([1.0, 0, 0])
    clear, h = earth_clearance(rx, sat[None, :], g)
    assert clear[0]
    assert h[0] == pytest.approx(g + (h_p - g) * (A_M + g) / (B_M + g), abs=1e-6)
    assert abs(h[0] - h_p) < 0.004 * (h_p - g)


def test_rising_line_of_sight_clears_from_the_ground():
    """Reference: definition (module docstring), a receiver below the grazing height sees
    what is above its horizon; a segment through the Earth does not clear."""
    rx = geodetic_to_ecef(*KOUROU)
    up = rx / np.linalg.norm(rx)
    clear, h = earth_clearance(rx, (rx + 2e7 * up)[None, :], 100e3)
    assert clear[0] and h[0] == pytest.approx(KOUROU[2], abs=100.0)
    clear, _ = earth_clearance(rx, (-rx * 3.0)[None, :], 0.0)
    assert not clear[0]


def test_clearance_against_sampled_heights():
    """Reference: independent check, geodetic heights (Bowring) of points sampled along
    random segments from a receiver at 500 km to GPS-orbit points; away from a 2 km band
    around the grazing height the verdicts agree."""
    rng = np.random.default_rng(3)
    g = 100e3
    rx = geodetic_to_ecef(0.3, 1.0, 500e3)
    dirs = rng.standard_normal((400, 3))
    sats = dirs / np.linalg.norm(dirs, axis=1, keepdims=True) * 26.56e6
    clear, _ = earth_clearance(rx, sats, g)
    s = np.linspace(0.0, 1.0, 4001)
    checked = 0
    for sat, ok in zip(sats, clear, strict=True):
        pts = rx + s[:, None] * (sat - rx)
        _, _, h = ecef_to_geodetic(pts)
        k = int(np.argmin(h))
        if k == 0:  # rising: clear by definition
            assert ok
            continue
        if abs(h[k] - g) < 2e3:
            continue
        assert bool(ok) == bool(h[k] > g)
        checked += 1
    assert checked > 100


# --- angles -------------------------------------------------------------------------------


def test_elevation_azimuth_closed_form():
    """Reference: the local ENU axes (columns of lvnav.frames.R_EN_enu): zenith 90 deg, a
    point on the horizontal plane due north at azimuth 0, east at 90 deg, south-west at -135."""
    rx = geodetic_to_ecef(*KOUROU)
    R_EN = R_EN_enu(*KOUROU[:2])
    e, n, u = R_EN[:, 0], R_EN[:, 1], R_EN[:, 2]
    sats = rx + 2e7 * np.array([u, n, e, -(n + e) / math.sqrt(2), (n + u) / math.sqrt(2)])
    el, az = elevation_azimuth(rx, sats)
    assert el == pytest.approx([math.pi / 2, 0.0, 0.0, 0.0, math.pi / 4], abs=1e-12)
    assert az[1:4] == pytest.approx([0.0, math.pi / 2, -3 * math.pi / 4], abs=1e-12)
    assert az[4] == pytest.approx(0.0, abs=1e-12)


def test_antenna_elevation_follows_attitude():
    """Reference: closed form, a body turned by 30 deg about the local east axis from nose-up:
    the zenith is 60 deg above the antenna plane of a nose-mounted antenna; the boresight
    itself is at 90 deg."""
    R_EN = R_EN_enu(*KOUROU[:2])
    R_EB0 = R_EN @ R_NB_NOSE_UP
    tilt = quat_to_rotmat(quat_from_axis_angle(R_EN[:, 0], math.radians(30.0)))
    R_EB = tilt @ R_EB0
    u = np.array([R_EN[:, 2], R_EB[:, 0]])
    ant = antenna_elevation(u, R_EB, (1.0, 0.0, 0.0))
    assert ant == pytest.approx([math.radians(60.0), math.pi / 2], abs=1e-12)
    side = antenna_elevation(u, R_EB, (0.0, 0.0, 2.0))  # boresight along Z_B, unnormalized
    assert side[1] == pytest.approx(0.0, abs=1e-12)


def test_elevation_mask_only_near_the_ground():
    """Reference: the rule of VisibilityParameters, the 5 deg elevation mask below 10 km."""
    params = VisibilityParameters()
    R_EN = R_EN_enu(*KOUROU[:2])
    for h, expected in ((20.0, False), (30e3, True)):
        rx = geodetic_to_ecef(KOUROU[0], KOUROU[1], h)
        d = math.cos(math.radians(3.0)) * R_EN[:, 1] + math.sin(math.radians(3.0)) * R_EN[:, 2]
        vis = visibility(rx, R_EN @ R_NB_NOSE_UP, (rx + 2e7 * d)[None, :], params)
        assert vis.earth_clear[0] and vis.above_antenna_mask[0]
        assert bool(vis.visible[0]) == expected


def test_antenna_mask_hides_the_sky_behind_a_horizontal_antenna(constellation):
    """Reference: definition, with the nose (and antenna) pointing north on the horizontal
    plane, only satellites with a northward line of sight are above a 0 deg antenna mask."""
    rx = geodetic_to_ecef(*KOUROU)
    R_EN = R_EN_enu(*KOUROU[:2])
    R_NB = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    sats = constellation.satellites_at(0.0)
    vis = visibility(rx, R_EN @ R_NB, sats.p_true_E, VisibilityParameters())
    north = vis.u_E @ R_EN[:, 1]
    assert np.array_equal(vis.above_antenna_mask, north >= 0.0)
    assert np.any(vis.visible) and np.any(~vis.above_antenna_mask & (vis.elevation_rad > 0.1))


# --- channels -------------------------------------------------------------------------------


def test_select_channels_by_priority_and_keep():
    """Reference: the documented rule, hand-worked: kept satellites first, then by priority,
    ties to the lower index."""
    cand = np.array([True, True, False, True, True, True])
    prio = np.array([0.1, 0.9, 5.0, 0.5, 0.9, 0.2])
    assert np.flatnonzero(select_channels(cand, prio, 3)).tolist() == [1, 3, 4]
    keep = np.array([True, False, True, False, False, False])
    assert np.flatnonzero(select_channels(cand, prio, 3, keep)).tolist() == [0, 1, 4]
    assert np.flatnonzero(select_channels(cand, prio, 10)).tolist() == [0, 1, 3, 4, 5]


def test_cn0_selection_rule(constellation):
    """Reference: definition, "cn0" picks the highest C/N0, which with the pattern's monotone
    loss is again the highest antenna elevation; the threshold removes low-C/N0 satellites."""
    rx = geodetic_to_ecef(*KOUROU)
    R_EB = R_EN_enu(*KOUROU[:2]) @ R_NB_NOSE_UP
    sats = constellation.satellites_at(0.0)
    pattern = AntennaPattern()
    for rule in ("antenna_elevation", "cn0"):
        params = VisibilityParameters(n_channels=4, selection=rule, min_cn0_dbhz=0.0)
        vis = visibility(rx, R_EB, sats.p_true_E, params)
        tr = track(vis, sats.healthy, pattern.cn0_dbhz(vis.antenna_elevation_rad), params)
        top = np.argsort(-np.where(vis.visible, vis.antenna_elevation_rad, -9.0))[:4]
        assert set(np.flatnonzero(tr)) == set(top)
    params = VisibilityParameters(min_cn0_dbhz=45.0)
    vis = visibility(rx, R_EB, sats.p_true_E, params)
    cn0 = pattern.cn0_dbhz(vis.antenna_elevation_rad)
    tr = track(vis, sats.healthy, cn0, params)
    assert np.all(cn0[tr] >= 45.0) and tr.sum() < vis.visible.sum()


# --- along a trajectory -----------------------------------------------------------------------


def ascent(t):
    """A synthetic ascent from the Kourou pad: height 400 km (1 - (1 - t/600)^2), downrange
    1200 km (t/600)^2 towards the north-east, the nose along the velocity (vertical at lift-off,
    parallel to the pad's horizontal plane at 600 s). Returns p_E (m, 3), R_EB (m, 3, 3)."""
    lat, lon, h0 = KOUROU
    R_EN = R_EN_enu(lat, lon)
    pad = geodetic_to_ecef(lat, lon, h0)
    x = np.asarray(t, dtype=float) / 600.0
    dr = 1200e3 * x * x
    up = 400e3 * (1.0 - (1.0 - x) ** 2)
    ne = (R_EN[:, 0] + R_EN[:, 1]) / math.sqrt(2.0)
    # the pad's tangent plane rises above the curved Earth by dr^2 / (2 r): take it off
    r0 = np.linalg.norm(pad)
    up_total = up - dr * dr / (2.0 * r0)
    p = pad + dr[:, None] * ne + up_total[:, None] * R_EN[:, 2]
    vel = (1200e3 * 2 * x)[:, None] * ne + (400e3 * 2 * (1 - x))[:, None] * R_EN[:, 2] + 1e-9
    X = vel / np.linalg.norm(vel, axis=1, keepdims=True)
    Z = np.cross(X, R_EN[:, 0] - R_EN[:, 1])
    Z /= np.linalg.norm(Z, axis=1, keepdims=True)
    Y = np.cross(Z, X)
    return p, np.stack([X, Y, Z], axis=-1)


def _ray_min_heights(p_rx, p_sats, n=2001):
    s = np.linspace(0.0, 1.0, n)
    pts = p_rx + s[None, :, None] * (p_sats[:, None, :] - p_rx)
    _, _, h = ecef_to_geodetic(pts.reshape(-1, 3))
    h = h.reshape(len(p_sats), n)
    return h.min(axis=1), h[:, 0]


@pytest.fixture(scope="module")
def wide_antenna():
    """A nearly omnidirectional antenna that tracks far below the local horizon, so that the
    Earth-clearance test is what decides."""
    antenna = AntennaPattern(loss_at_90deg_db=3.0, max_loss_db=6.0)
    return ReceiverConfig(antenna_mask_deg=-80.0, channels=24, min_cn0_dbhz=30.0,
                          antenna=antenna)


def test_no_earth_hidden_satellite_is_ever_tracked(constellation, wide_antenna):
    """Reference: independent check, each tracked satellite's line of sight sampled every
    12 km and its heights computed by ecef_to_geodetic: never below the ellipsoid, and never
    below the grazing height (100 km, 1 km tolerance for the inflated ellipsoid) unless it rises
    from the receiver. The receiver model is the one the GpsReceiver system runs; the check
    bites: satellites above the antenna mask and hidden by the Earth occur along the way."""
    t = np.arange(0.0, 601.0, 10.0)
    p, R = ascent(t)
    model = ReceiverModel(wide_antenna, np.random.default_rng(0), KOUROU[2])
    x = model.initial_state()
    hidden_candidates = tracked_below_horizon = 0
    g = wide_antenna.grazing_height_m
    for k, tk in enumerate(t):
        sats = constellation.satellites_at(float(tk))
        obs, x, ep = model.epoch(x, float(tk), p[k], np.zeros(3), R[k], sats)
        tr = ep.tracked
        assert np.array_equal(np.asarray(obs.prn), sats.prn[tr])
        h_min, h_rx = _ray_min_heights(p[k], sats.p_true_E)
        hidden = h_min < 0.0
        hidden_candidates += int(np.sum(hidden & ep.visibility.above_antenna_mask))
        assert not np.any(tr & hidden)
        dips = h_min < h_rx - 1.0
        assert np.all(h_min[tr & dips] > g - 1e3)
        tracked_below_horizon += int(np.sum(tr & (ep.visibility.elevation_rad < 0.0)))
    assert hidden_candidates > 50
    assert tracked_below_horizon > 20


def test_visibility_along_trajectory(constellation, wide_antenna):
    """Reference: the receiver model's own tracking loop (same rules, same channel carry-over)
    and the counts' definitions: tracked <= visible and <= channels, PDOP finite from four
    tracked satellites and equal to the unit-weight PDOP of the tracked lines of sight."""
    t = np.arange(0.0, 601.0, 20.0)
    p, R = ascent(t)
    for params in (ReceiverConfig(), wide_antenna):
        vt = visibility_along_trajectory(t, p, R, constellation.satellites_at, params)
        assert vt.visible.shape == (t.size, constellation.prn.size)
        assert np.all(vt.n_tracked <= vt.n_visible)
        assert np.all(vt.n_tracked <= params.channels)
        assert np.array_equal(np.isfinite(vt.pdop), vt.n_tracked >= 4)
        assert np.all(vt.pdop[vt.n_tracked >= 4] >= 1.0)
        assert vt.height_m[-1] == pytest.approx(400e3, abs=20e3)
        model = ReceiverModel(params, np.random.default_rng(0), KOUROU[2])
        x = model.initial_state()
        for k, tk in enumerate(t):
            _, x, ep = model.epoch(x, float(tk), p[k], np.zeros(3), R[k],
                                   constellation.satellites_at(float(tk)))
            assert np.array_equal(ep.tracked, vt.tracked[k])
    # quaternions are accepted as well as matrices
    from lvnav.frames import rotmat_to_quat

    q = rotmat_to_quat(R)
    vq = visibility_along_trajectory(t, p, q, constellation.satellites_at, wide_antenna)
    assert np.array_equal(vq.tracked, vt.tracked)
    # at 400 km a nose-mounted antenna pointing along a horizontal velocity sees the sky ahead
    assert vt.n_tracked[0] >= 6
