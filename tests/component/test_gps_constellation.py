"""Tests of the nominal 24-slot GPS constellation.

Reference: GPS SPS Performance Standard (2001) Table 3-1, reference orbit slot assignments
(RAAN and argument of latitude per slot at 1993-07-01 00:00 UTC, GHA 18 h 36 min 14.4 s;
circular orbits, 55 deg, 26 559.7 km), and the closed forms of a circular orbit.
"""

import numpy as np
import pytest

from lvnav.models.gnss import (
    MU,
    NOMINAL_SLOTS,
    OMEGA_DOT_E,
    almanac_states,
    nominal_constellation,
)

WEEK = 2200
TOA_S = 100000.0

# Table 3-1 rows quoted for the test: slot -> (RAAN [deg], argument of latitude [deg]).
TABLE_ROWS = {
    "A1": (272.847, 268.126),
    "B3": (332.847, 309.976),
    "C2": (32.847, 11.796),
    "D3": (92.847, 35.156),
    "E4": (152.847, 333.686),
    "F1": (212.847, 238.886),
}
GHA_DEG = (18 + 36 / 60 + 14.4 / 3600) * 15


@pytest.fixture(scope="module")
def constellation():
    return nominal_constellation(WEEK, TOA_S)


def _orbital_velocity(p_E, v_E, constellation):
    """Velocity in the frame turning with the orbit planes (rate omega_dot about Z): the
    Keplerian velocity of the orbit, expressed in E axes."""
    rate = OMEGA_DOT_E - constellation.omega_dot[0]
    return v_E + np.cross([0.0, 0.0, rate], p_E)


def _orbit_geometry(p_E, v_orbit):
    """Inclination, node longitude (in E) and argument of latitude [rad] from a state."""
    h = np.cross(p_E, v_orbit)
    h /= np.linalg.norm(h, axis=1)[:, None]
    node = np.stack([-h[:, 1], h[:, 0], np.zeros(len(h))], axis=1)
    node /= np.linalg.norm(node, axis=1)[:, None]
    in_plane = np.cross(h, node)
    u = np.arctan2(np.sum(p_E * in_plane, axis=1), np.sum(p_E * node, axis=1))
    return np.arccos(h[:, 2]), np.arctan2(node[:, 1], node[:, 0]), u


def _wrap_deg(angle_deg):
    return (np.asarray(angle_deg) + 180.0) % 360.0 - 180.0


def test_records(constellation):
    """24 healthy circular records, PRN k in slot NOMINAL_SLOTS[k - 1] (A1 ... F4)."""
    assert len(constellation) == 24
    np.testing.assert_array_equal(constellation.prn, np.arange(1, 25))
    assert NOMINAL_SLOTS[:5] == ("A1", "A2", "A3", "A4", "B1") and NOMINAL_SLOTS[-1] == "F4"
    assert np.all(constellation.health == 0) and np.all(constellation.e == 0.0)
    assert np.all(constellation.full_week == WEEK) and np.all(constellation.week == WEEK % 1024)


def test_slot_geometry_at_toa(constellation):
    """At toa: inclination 55 deg, the six planes' nodes 60 deg apart in longitude, each node
    at RAAN - GHA of Table 3-1, and each slot at the table's argument of latitude."""
    p_E, v_E, _ = almanac_states(constellation, constellation.prn, WEEK, TOA_S)
    inclination, node, u = _orbit_geometry(p_E, _orbital_velocity(p_E, v_E, constellation))
    np.testing.assert_allclose(np.rad2deg(inclination), 55.0, atol=1e-9)
    node_deg = np.rad2deg(node).reshape(6, 4)
    np.testing.assert_allclose(_wrap_deg(node_deg - node_deg[:, :1]), 0.0, atol=1e-9)
    np.testing.assert_allclose(_wrap_deg(np.diff(node_deg[:, 0])), 60.0, atol=1e-9)
    for slot, (raan_deg, latitude_deg) in TABLE_ROWS.items():
        k = NOMINAL_SLOTS.index(slot)
        assert abs(_wrap_deg(np.rad2deg(node[k]) - (raan_deg - GHA_DEG))) < 1e-9
        assert abs(_wrap_deg(np.rad2deg(u[k]) - latitude_deg)) < 1e-9


def test_circular_orbit_closed_forms(constellation):
    """Radius 26 559.7 km at all times; the orbital speed sqrt(mu / a); the period
    2 pi sqrt(a^3 / mu) = 43077 s, within 5 s of half a sidereal day."""
    a = 26559.7e3
    t = TOA_S + np.linspace(0.0, 86400.0, 97)
    p_E, v_E, clock = almanac_states(constellation, 7, WEEK, t)
    np.testing.assert_allclose(np.linalg.norm(p_E, axis=1), a, rtol=1e-12)
    speed = np.linalg.norm(_orbital_velocity(p_E, v_E, constellation), axis=1)
    np.testing.assert_allclose(speed, np.sqrt(MU / a), rtol=1e-12)
    np.testing.assert_array_equal(clock, 0.0)
    period = 2 * np.pi * np.sqrt(a**3 / MU)
    assert abs(period - np.pi / OMEGA_DOT_E) < 5.5


def test_enough_satellites_are_visible_everywhere(constellation):
    """From a 10 deg x 15 deg grid of sea-level points, every 10 min over a day, at least 5
    satellites are above 5 deg elevation (8.3 on average)."""
    t = TOA_S + np.arange(0.0, 86400.0, 600.0)
    prn, time = np.meshgrid(constellation.prn, t, indexing="ij")
    p_E, _, _ = almanac_states(constellation, prn, WEEK, time)
    p_E = p_E.reshape(24, t.size, 3)
    lat, lon = np.meshgrid(
        np.deg2rad(np.arange(-85.0, 86.0, 10.0)), np.deg2rad(np.arange(-180.0, 180.0, 15.0))
    )
    up = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)
    up = up.reshape(-1, 3)
    los = p_E[:, None, :, :] - 6378137.0 * up[None, :, None, :]
    sin_elevation = np.sum(los * up[None, :, None, :], axis=-1) / np.linalg.norm(los, axis=-1)
    visible = np.sum(sin_elevation > np.sin(np.deg2rad(5.0)), axis=0)
    assert visible.min() >= 5
    assert 7.5 < visible.mean() < 9.5
