"""Validation of lvnav.analysis.orbit: osculating elements, apsides, plane geometry.

Each test names its reference: a published worked example, a closed form, or an identity.
"""

import itertools
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from lvnav.analysis import orbit
from lvnav.earth import A_M, GM_M3_S2

RNG_SEED = 20240612


def _angle_error(a_rad, b_rad):
    """|a - b| wrapped into [0, pi], rad."""
    d = (a_rad - b_rad) % (2.0 * math.pi)
    return min(d, 2.0 * math.pi - d)


def test_vallado_example_2_5():
    """Vallado, Fundamentals of Astrodynamics and Applications, Example 2-5 (RV2COE).

    r = [6524.834, 6862.875, 6448.296] km, v = [4.901327, 5.533756, -1.976341] km/s,
    GM = 398600.4418 km^3/s^2. Printed: p = 11067.790 km, a = 36127.343 km, e = 0.832853,
    i = 87.870 deg, RAAN = 227.898 deg, omega = 53.38 deg, nu = 92.335 deg.

    e, RAAN, omega and nu are checked to the printed digits (half a unit of the last one).
    The book's p, a and i carry the rounding of its intermediate steps: in double precision
    these inputs give p = 11067.798 km, a = 36127.338 km (vis-viva, computed independently
    below, agrees to 1 um) and i = 87.8691 deg, so those three are checked to 0.01 km and
    0.001 deg. The printed u = 145.60 deg disagrees with the book's own omega + nu (145.715),
    so u is checked against omega + nu instead.
    """
    gm = 398600.4418e9
    p = np.array([6524.834, 6862.875, 6448.296]) * 1e3
    v = np.array([4.901327, 5.533756, -1.976341]) * 1e3
    el = orbit.osculating_elements(p, v, gm)
    assert el.eccentricity == pytest.approx(0.832853, abs=5e-7)
    assert math.degrees(el.raan_rad) == pytest.approx(227.898, abs=5e-4)
    assert math.degrees(el.argument_of_perigee_rad) == pytest.approx(53.38, abs=5e-3)
    assert math.degrees(el.true_anomaly_rad) == pytest.approx(92.335, abs=5e-4)
    semi_latus_km = el.semi_major_axis_m * (1 - el.eccentricity**2) / 1e3
    assert semi_latus_km == pytest.approx(11067.790, abs=1e-2)
    assert el.semi_major_axis_m / 1e3 == pytest.approx(36127.343, abs=1e-2)
    assert math.degrees(el.inclination_rad) == pytest.approx(87.870, abs=1e-3)
    vis_viva_a = 1.0 / (2.0 / np.linalg.norm(p) - (v @ v) / gm)
    assert el.semi_major_axis_m == pytest.approx(vis_viva_a, abs=1e-6)
    u = el.argument_of_perigee_rad + el.true_anomaly_rad
    assert _angle_error(el.argument_of_latitude_rad, u) < 1e-12
    summary = el.as_summary()
    assert set(summary) == {
        "perigee_altitude_km", "apogee_altitude_km", "inclination_deg", "raan_deg",
        "argument_of_latitude_deg", "semi_major_axis_km", "eccentricity",
    }
    assert all(type(value) is float for value in summary.values())
    assert summary["semi_major_axis_km"] == pytest.approx(36127.343, abs=1e-2)
    assert summary["raan_deg"] == pytest.approx(227.898, abs=5e-4)


_A_M = (A_M + 300e3, 4.2164e7)
_E = (0.0, 1e-12, 1e-6, 0.01, 0.3, 0.8)
_I = (0.0, 1e-12, 1e-6, 0.1, math.pi / 2, 1.7, math.pi - 1e-6, math.pi)
_RAAN = (1.0, 4.0)
_ARGP = (0.0, 2.5, 5.9)
_NU = (0.0, math.pi, 5.0)


def test_round_trip_grid():
    """Identity: elements -> state -> elements -> state over a grid including near-circular
    (e = 0, 1e-12, 1e-6), near-equatorial (i = 0, 1e-12, 1e-6, pi - 1e-6, pi) and polar orbits.

    The state always round-trips; a, e, i always; u always (for equatorial orbits, measured
    from the X axis, i.e. RAAN + u); RAAN where the plane is not equatorial; omega and nu where
    the orbit is not circular.
    """
    for a, e, i, raan, argp, nu in itertools.product(_A_M, _E, _I, _RAAN, _ARGP, _NU):
        p, v = orbit.state_from_elements((a, e, i, raan, argp, nu))
        el = orbit.osculating_elements(p, v)
        p2, v2 = orbit.state_from_elements(el)
        assert_allclose(p2, p, rtol=0, atol=1e-9 * np.linalg.norm(p))
        assert_allclose(v2, v, rtol=0, atol=1e-9 * np.linalg.norm(v))
        assert el.semi_major_axis_m == pytest.approx(a, rel=1e-11)
        assert el.eccentricity == pytest.approx(e, abs=1e-12)
        assert el.inclination_rad == pytest.approx(i, abs=1e-12)
        for angle in (el.raan_rad, el.argument_of_perigee_rad, el.true_anomaly_rad,
                      el.argument_of_latitude_rad):
            assert 0.0 <= angle < 2.0 * math.pi
        equatorial = math.sin(i) < orbit.EQUATORIAL_TOLERANCE
        circular = e < orbit.CIRCULAR_TOLERANCE
        if equatorial:
            assert el.raan_rad == 0.0
            # Prograde: longitude raan + u; retrograde: the motion runs the other way.
            sign = 1.0 if i < 1.0 else -1.0
            assert _angle_error(el.argument_of_latitude_rad, sign * raan + argp + nu) < 1e-9
        else:
            assert _angle_error(el.raan_rad, raan) < 1e-9
            assert _angle_error(el.argument_of_latitude_rad, argp + nu) < 1e-9
        if circular:
            assert el.argument_of_perigee_rad == 0.0
            assert el.true_anomaly_rad == el.argument_of_latitude_rad
        elif not equatorial:
            tol = 1e-9 / e  # the eccentricity vector's direction is known to ~1e-16 / e
            assert _angle_error(el.argument_of_perigee_rad, argp) < tol
            assert _angle_error(el.true_anomaly_rad, nu) < tol


def test_random_states_round_trip():
    """Identity: random elliptic states (fixed seed) -> elements -> state."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(200):
        p = rng.normal(size=3)
        p *= rng.uniform(6.4e6, 4e7) / np.linalg.norm(p)
        v_circ = orbit.circular_orbit_speed(np.linalg.norm(p))
        v = rng.normal(size=3)
        v *= rng.uniform(0.1, 1.35) * v_circ / np.linalg.norm(v)
        p2, v2 = orbit.state_from_elements(orbit.osculating_elements(p, v))
        assert_allclose(p2, p, rtol=0, atol=1e-9 * np.linalg.norm(p))
        assert_allclose(v2, v, rtol=0, atol=1e-9 * np.linalg.norm(v))


def test_circular_orbit_1450_km():
    """Closed form: a circular orbit of radius A_M + 1450 km (speed sqrt(GM/r), horizontal)
    has perigee and apogee altitudes 1450 km to 1 mm and period 2 pi sqrt(a^3 / GM)."""
    r = A_M + 1450e3
    i = math.radians(69.5)
    p = np.array([r, 0.0, 0.0])
    v = orbit.circular_orbit_speed(r) * np.array([0.0, math.cos(i), math.sin(i)])
    el = orbit.osculating_elements(p, v)
    assert el.perigee_altitude_km == pytest.approx(1450.0, abs=1e-6)
    assert el.apogee_altitude_km == pytest.approx(1450.0, abs=1e-6)
    assert el.semi_major_axis_m == pytest.approx(r, abs=1e-3)
    assert el.period_s == pytest.approx(2 * math.pi * math.sqrt(r**3 / GM_M3_S2), rel=1e-12)
    assert el.inclination_rad == pytest.approx(i, abs=1e-12)
    assert el.eccentricity < orbit.CIRCULAR_TOLERANCE
    assert el.argument_of_perigee_rad == 0.0
    r_p, r_a = orbit.apsis_radii(p, v)
    assert r_p == pytest.approx(r, abs=1e-3)
    assert r_a == pytest.approx(r, abs=1e-3)
    assert orbit.flight_path_angle(p, v) == pytest.approx(0.0, abs=1e-15)


def test_apsis_radii_match_elements():
    """Closed form: apsis_radii = (a (1 - e), a (1 + e)) of the elements, at any true anomaly;
    a hyperbolic state has r_a = inf and osculating_elements refuses it."""
    for a, e, nu in itertools.product(_A_M, (0.0, 1e-6, 0.01, 0.3, 0.8), _NU):
        p, v = orbit.state_from_elements((a, e, 0.9, 1.0, 2.5, nu))
        r_p, r_a = orbit.apsis_radii(p, v)
        assert r_p == pytest.approx(a * (1 - e), rel=1e-11)
        assert r_a == pytest.approx(a * (1 + e), rel=1e-11)
        el = orbit.osculating_elements(p, v)
        assert el.perigee_radius_m == pytest.approx(r_p, rel=1e-12)
        assert el.apogee_radius_m == pytest.approx(r_a, rel=1e-12)
    p = np.array([7e6, 0.0, 0.0])
    v = np.array([0.0, 1.1 * math.sqrt(2 * GM_M3_S2 / 7e6), 0.0])
    r_p, r_a = orbit.apsis_radii(p, v)
    assert r_a == math.inf
    assert r_p == pytest.approx(7e6, rel=1e-12)
    with pytest.raises(ValueError, match="elliptic"):
        orbit.osculating_elements(p, v)


def test_flight_path_angle():
    """Closed form: tan gamma = e sin nu / (1 + e cos nu) (Vallado eq. 2-97): zero at the
    apsides, positive after perigee (climbing), negative after apogee."""
    a, e = A_M + 5000e3, 0.2
    for nu in np.linspace(0.0, 2 * math.pi, 13):
        p, v = orbit.state_from_elements((a, e, 1.2, 0.3, 0.7, nu))
        expected = math.atan2(e * math.sin(nu), 1 + e * math.cos(nu))
        assert orbit.flight_path_angle(p, v) == pytest.approx(expected, abs=1e-13)
    p0, v0 = orbit.state_from_elements((a, e, 1.2, 0.3, 0.7, 0.0))
    p1, v1 = orbit.state_from_elements((a, e, 1.2, 0.3, 0.7, math.pi))
    assert abs(orbit.flight_path_angle(p0, v0)) < 1e-15
    assert abs(orbit.flight_path_angle(p1, v1)) < 1e-15
    pp, vp = orbit.state_from_elements((a, e, 1.2, 0.3, 0.7, 0.3))
    pm, vm = orbit.state_from_elements((a, e, 1.2, 0.3, 0.7, math.pi + 0.3))
    assert orbit.flight_path_angle(pp, vp) > 0.0
    assert orbit.flight_path_angle(pm, vm) < 0.0
    gammas = orbit.flight_path_angle(np.stack([pp, pm]), np.stack([vp, vm]))
    assert gammas.shape == (2,)


def test_orbit_plane_normal_is_angular_momentum():
    """Identity: orbit_plane_normal(i, RAAN) = h / |h| of any state with those elements."""
    for i, raan in itertools.product((0.0, 0.3, math.pi / 2, 2.0, math.pi), (0.0, 1.0, 4.0)):
        p, v = orbit.state_from_elements((A_M + 700e3, 0.05, i, raan, 1.0, 2.0))
        h = np.cross(p, v)
        assert_allclose(orbit.orbit_plane_normal(i, raan), h / np.linalg.norm(h), atol=1e-14)


def test_raan_through_point_geometry():
    """Launch-window geometry (Napier, right spherical triangle: sin u = sin lat / sin i): the
    plane returned contains the point (h_hat . p = 0) and, ascending, moves northwards there
    ((h_hat x p)_z > 0; descending < 0); it matches the RAAN used to build the point."""
    rng = np.random.default_rng(RNG_SEED)
    for i_deg in (5.2, 45.0, 69.5, 90.0, 97.4, 140.0):
        i = math.radians(i_deg)
        max_lat = min(i, math.pi - i)
        for _ in range(30):
            lat = rng.uniform(-0.999, 0.999) * max_lat
            lon = rng.uniform(0.0, 2 * math.pi)
            p = 7e6 * np.array([math.cos(lat) * math.cos(lon),
                                math.cos(lat) * math.sin(lon), math.sin(lat)])
            for ascending in (True, False):
                raan = orbit.raan_through_point(p, i, ascending=ascending)
                assert 0.0 <= raan < 2 * math.pi
                n = orbit.orbit_plane_normal(i, raan)
                assert abs(n @ p) < 1e-9 * 7e6
                north = np.cross(n, p)[2]
                assert (north > 0.0) if ascending else (north < 0.0)
        # Build a point from (i, RAAN, u) with cos u > 0: it is ascending there.
        for raan, u in ((0.4, 0.3), (3.0, -0.8), (5.5, 1.2)):
            p, _ = orbit.state_from_elements((7e6, 0.0, i, raan, 0.0, u))
            assert _angle_error(orbit.raan_through_point(p, i), raan) < 1e-12
            assert _angle_error(orbit.raan_through_point(p, i, ascending=False), raan) > 1e-3


def test_raan_through_equatorial_point_is_its_longitude():
    """Geometry: a point on the equator is a node, so the ascending RAAN is its right
    ascension atan2(y, x), and the descending one is 180 deg away."""
    for lon in (0.0, 0.7, 3.0, 5.9):
        p = 6.9e6 * np.array([math.cos(lon), math.sin(lon), 0.0])
        for i in (0.1, 1.0, math.pi / 2, 1.7):
            assert _angle_error(orbit.raan_through_point(p, i), lon) < 1e-14
            assert _angle_error(orbit.raan_through_point(p, i, False), lon + math.pi) < 1e-14


def test_raan_through_point_out_of_reach():
    """Geometry: no plane of inclination i reaches |lat| > min(i, 180 deg - i)."""
    lat = math.radians(40.0)
    p = 7e6 * np.array([math.cos(lat), 0.0, math.sin(lat)])
    with pytest.raises(ValueError, match="latitude"):
        orbit.raan_through_point(p, math.radians(39.0))
    with pytest.raises(ValueError, match="latitude"):
        orbit.raan_through_point(-p, math.radians(39.0))
    with pytest.raises(ValueError, match="latitude"):
        orbit.raan_through_point(p, math.radians(141.0))  # retrograde: reaches 39 deg only
    orbit.raan_through_point(p, math.radians(139.0))  # reaches 41 deg
    with pytest.raises(ValueError, match="inclination"):
        orbit.raan_through_point(p, -0.1)


def test_degenerate_states_rejected():
    """Closed form: twice the circular speed exceeds escape speed sqrt(2 GM / r) (energy > 0),
    and radial motion has no plane; both raise, as do invalid elements (e >= 1, a <= 0)."""
    p = np.array([7e6, 0.0, 0.0])
    with pytest.raises(ValueError):
        orbit.osculating_elements(p, [0.0, 2 * math.sqrt(GM_M3_S2 / 7e6), 0.0])
    with pytest.raises(ValueError, match="rectilinear"):
        orbit.osculating_elements(p, [1000.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        orbit.state_from_elements((7e6, 1.0, 0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        orbit.state_from_elements((-7e6, 0.1, 0.0, 0.0, 0.0, 0.0))
