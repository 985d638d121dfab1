"""Validation of the broadcast-ephemeris satellite states against IGS precise products.

References (tests/data/gnss/README.md):
- orbits: brdc1820.10n vs igs15904.sp3 (IGS final, 2010-07-01, 15 min); brdc1180.21n vs
  COD0MGXFIN_20211180000_01D_05M_ORB.SP3 (CODE MGEX final, 2021-04-28, 5 min);
  BRDM00DLR_S_20230730000_01D_MN.rnx vs COD0OPSRAP_20230730000_01D_05M_ORB.SP3 (CODE rapid,
  2023-03-14). The README quotes an independent IS-GPS-200 implementation: median 1.64 m /
  p95 3.30 m, median 1.55 m / p95 2.40 m, and G01 1.41-1.46 m, G02 0.75-0.79 m.
- clocks: brdc1820.10n vs igs15904.clk (IGS final clocks, RINEX clock 3.00) and brdc1180.21n
  vs COD0MGXFIN_20211180000_01D_30S_CLK.CLK (CODE MGEX final clocks, RINEX clock 3.04).
- the closed form of the velocity (central finite difference of the positions) and of the
  relativistic clock term (IS-GPS-200 20.3.3.3.3.1: F e sqrt(A) sin E = -2 r.v / c^2).

Broadcast orbits give the antenna phase centre and SP3 the centre of mass, hence a floor of
1-2 m. SP3 positions are at the epoch in GPS time, in ECEF: the comparison is at the same
instant and in the same frame (no light time).
"""

import dataclasses

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.models.gnss import (
    C,
    read_navigation_file,
    read_rinex_clock,
    read_sp3,
    satellite_states,
    seconds_between,
    select_ephemeris,
)

MAX_AGE_S = 7200.0
"""Only instants within 2 h of the toe of the record used are compared."""


@pytest.fixture(scope="module")
def nav_2010():
    return read_navigation_file(gnss_path("brdc1820.10n"))


@pytest.fixture(scope="module")
def nav_2021():
    return read_navigation_file(gnss_path("brdc1180.21n"))


def _healthy_prns(nav, excluded=()):
    e = nav.ephemerides
    return [int(p) for p in np.unique(e.prn[e.health == 0]) if p not in excluded]


def _orbit_differences(nav, orbit, excluded=()):
    """3D broadcast - precise distances [m] at the SP3 epochs within 2 h of toe."""
    distances = []
    for prn in _healthy_prns(nav, excluded):
        if prn not in orbit.prn:
            continue
        j = int(np.flatnonzero(orbit.prn == prn)[0])
        index = select_ephemeris(nav, prn, orbit.gps_week, orbit.gps_seconds)
        e = nav.ephemerides
        age = seconds_between(orbit.gps_week, orbit.gps_seconds, e.week[index], e.toe[index])
        p_E, _, _ = satellite_states(nav, prn, orbit.gps_week, orbit.gps_seconds)
        d = np.linalg.norm(p_E - orbit.p_E[:, j], axis=1)
        distances.append(d[(np.abs(age) <= MAX_AGE_S) & np.isfinite(d)])
    return np.concatenate(distances)


def _clock_differences(nav, clock):
    """Broadcast - precise clock offsets [s] at the clock epochs within 2 h of toe.

    The precise clocks omit the periodic relativistic term; it is added to them as
    -2 r.v / c^2 from the broadcast state, the IGS convention.
    """
    differences = []
    for prn in _healthy_prns(nav):
        if prn not in clock.prn:
            continue
        j = int(np.flatnonzero(clock.prn == prn)[0])
        index = select_ephemeris(nav, prn, clock.gps_week, clock.gps_seconds)
        e = nav.ephemerides
        age = seconds_between(clock.gps_week, clock.gps_seconds, e.week[index], e.toe[index])
        p_E, v_E, dt_sv = satellite_states(nav, prn, clock.gps_week, clock.gps_seconds)
        relativity = -2.0 * np.sum(p_E * v_E, axis=1) / C**2
        d = dt_sv - (clock.clock_s[:, j] + relativity)
        differences.append(d[(np.abs(age) <= MAX_AGE_S) & np.isfinite(d)])
    return np.concatenate(differences)


def test_orbits_2010_vs_igs_final(nav_2010):
    """brdc1820.10n vs igs15904.sp3, healthy SVs within 2 h of toe, PRN01 excluded (and PRN25,
    unhealthy all day): measured median 1.64 m, p95 3.30 m over 2880 samples."""
    d = _orbit_differences(nav_2010, read_sp3(gnss_path("igs15904.sp3")), excluded=(1,))
    assert d.size >= 2800
    assert np.median(d) < 2.5
    assert np.percentile(d, 95) < 4.5


def test_orbits_2021_vs_code_mgex_final(nav_2021):
    """brdc1180.21n vs COD0MGXFIN_20211180000_01D_05M_ORB.SP3: measured median 1.55 m,
    p95 2.40 m over 2261 samples."""
    orbit = read_sp3(gnss_path("COD0MGXFIN_20211180000_01D_05M_ORB.SP3"))
    d = _orbit_differences(nav_2021, orbit)
    assert d.size >= 2200
    assert np.median(d) < 2.5
    assert np.percentile(d, 95) < 4.5


def test_orbits_rinex3_vs_code_rapid():
    """BRDM00DLR_S_20230730000_01D_MN.rnx vs COD0OPSRAP_20230730000_01D_05M_ORB.SP3 at its three
    epochs: measured G01 1.41-1.46 m, G02 0.75-0.79 m (README: the same)."""
    nav = read_navigation_file(gnss_path("BRDM00DLR_S_20230730000_01D_MN.rnx"))
    orbit = read_sp3(gnss_path("COD0OPSRAP_20230730000_01D_05M_ORB.SP3"))
    for prn in (1, 2):
        j = int(np.flatnonzero(orbit.prn == prn)[0])
        p_E, _, _ = satellite_states(nav, prn, orbit.gps_week, orbit.gps_seconds)
        d = np.linalg.norm(p_E - orbit.p_E[:, j], axis=1)
        assert d.shape == (3,)
        assert np.all(d < 3.0), (prn, d)


def test_clocks_2010_vs_igs_final(nav_2010):
    """brdc1820.10n vs igs15904.clk (00:00-00:55 GPST): median |difference| 2.1 ns measured.
    The constellation-wide median difference is +1.6 ns (broadcast later than IGS): a bias of
    the broadcast clock datum, not tuned away; asserted only to stay within 5 ns."""
    d = _clock_differences(nav_2010, read_rinex_clock(gnss_path("igs15904.clk")))
    assert d.size >= 300
    assert np.median(np.abs(d)) < 10e-9
    assert abs(np.median(d)) < 5e-9


def test_clocks_2021_vs_code_mgex_final(nav_2021):
    """brdc1180.21n vs COD0MGXFIN_20211180000_01D_30S_CLK.CLK (19:30-20:30 GPST): median
    |difference| 1.2 ns measured; constellation-wide median -1.0 ns."""
    clock = read_rinex_clock(gnss_path("COD0MGXFIN_20211180000_01D_30S_CLK.CLK"))
    d = _clock_differences(nav_2021, clock)
    assert d.size >= 3000
    assert np.median(np.abs(d)) < 10e-9
    assert abs(np.median(d)) < 5e-9


def test_velocity_is_the_derivative_of_position(nav_2010):
    """Analytic velocity vs the central difference of positions (h = 0.5 s), one record per
    PRN held fixed, from 4 h before to 4 h after its toe: below 1 mm/s."""
    e = nav_2010.ephemerides
    h = 0.5
    offsets = np.linspace(-4 * 3600.0, 4 * 3600.0, 33)
    for prn in (2, 5, 13, 24, 31):
        k = int(np.flatnonzero((e.prn == prn) & (e.health == 0))[3])
        record = e.subset([k])
        t = e.toe[k] + offsets
        p_plus, _, _ = satellite_states(record, prn, e.week[k], t + h)
        p_minus, _, _ = satellite_states(record, prn, e.week[k], t - h)
        _, v_E, _ = satellite_states(record, prn, e.week[k], t)
        error = np.linalg.norm(v_E - (p_plus - p_minus) / (2 * h), axis=1)
        assert np.max(error) < 1e-3, (prn, np.max(error))


def test_relativistic_clock_term_equals_minus_two_r_dot_v(nav_2010):
    """F e sqrt(A) sin E (in the clock offset) equals -2 r.v / c^2 from the position and
    velocity (a Keplerian identity; the radius corrections crs, crc add up to
    2 r dnu/dt (|crs| + |crc|) * 2 / c^2, about 0.05 ns here)."""
    e = nav_2010.ephemerides
    k = int(np.flatnonzero((e.prn == 7) & (e.health == 0))[0])
    record = e.subset([k])
    t = e.toe[k] + np.linspace(-7200.0, 7200.0, 25)
    p_E, v_E, with_relativity = satellite_states(record, 7, e.week[k], t)
    no_relativity = dataclasses.replace(record, e=np.zeros(1))
    polynomial = record.af0 + record.af1 * (t - record.toc) + record.af2 * (t - record.toc) ** 2
    relativity = -2.0 * np.sum(p_E * v_E, axis=1) / C**2
    assert np.max(np.abs(relativity)) > 5e-9  # e = 0.0107: the term is worth checking
    np.testing.assert_allclose(with_relativity - polynomial, relativity, rtol=0, atol=0.1e-9)
    _, _, circular = satellite_states(no_relativity, 7, e.week[k], t)
    np.testing.assert_allclose(circular, polynomial, rtol=0, atol=1e-18)


def test_tgd_is_subtracted_only_on_request(nav_2010):
    """include_tgd=False (default) gives the ionosphere-free clock; True subtracts T_GD."""
    t = 345600.0 + 600.0
    _, _, free = satellite_states(nav_2010, 2, 1590, t)
    _, _, l1 = satellite_states(nav_2010, 2, 1590, t, include_tgd=True)
    k = select_ephemeris(nav_2010, 2, 1590, t)
    np.testing.assert_allclose(l1, free - nav_2010.ephemerides.tgd[k], rtol=0, atol=1e-20)
    assert nav_2010.ephemerides.tgd[k][0] != 0.0


def test_shapes():
    """A scalar request gives n = 1: p_E (1, 3), v_E (1, 3), clock (1,); prn, week and
    seconds broadcast together."""
    nav = read_navigation_file(gnss_path("BRDM00DLR_S_20230730000_01D_MN.rnx"))
    p_E, v_E, clock = satellite_states(nav, 1, 2253, 172800.0)
    assert p_E.shape == (1, 3) and v_E.shape == (1, 3) and clock.shape == (1,)
    p_E, v_E, clock = satellite_states(nav, [1, 2], 2253, [[172800.0], [173100.0]])
    assert p_E.shape == (4, 3) and v_E.shape == (4, 3) and clock.shape == (4,)
    p_one, _, _ = satellite_states(nav, 2, 2253, 173100.0)
    np.testing.assert_array_equal(p_E[3], p_one[0])
    assert 2.5e7 < np.linalg.norm(p_one) < 2.7e7


def test_full_weeks_across_a_week_crossover(nav_2010):
    """The same instant written in the next or previous week gives the same state; a record
    with toe near the end of a week serves an instant early in the next week."""
    reference = satellite_states(nav_2010, 3, 1590, 345600.0 + 1234.5)
    for week, seconds in (
        (1591, 345600.0 + 1234.5 - 604800.0),
        (1589, 345600.0 + 1234.5 + 604800.0),
    ):
        for a, b in zip(reference, satellite_states(nav_2010, 3, week, seconds), strict=True):
            np.testing.assert_array_equal(a, b)
    e = nav_2010.ephemerides
    k = int(np.flatnonzero((e.prn == 3) & (e.health == 0))[0])
    record = e.subset([k])
    shift = 604784.0 - e.toe[k]  # move the record to toe = toc = 604784 s of week 1590
    moved = dataclasses.replace(record, toe=record.toe + shift, toc=record.toc + shift)
    before = satellite_states(moved, 3, 1590, 604790.0)
    after = satellite_states(moved, 3, 1591, 10.0)
    same_instant = satellite_states(moved, 3, 1590, 604810.0)
    for a, b in zip(after, same_instant, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    # 20 s apart in time, some 60 km apart in space: no week was lost or gained.
    distance = np.linalg.norm(after[0] - before[0])
    assert 0.04e6 < distance < 0.1e6


def test_unhealthy_records_are_never_used(nav_2010):
    """brdc1820.10n: PRN25 (SVN62, not yet set healthy) has health 63 in all its records, so
    asking for it raises; PRN01 (SVN49) has one healthy record (toe 06:00) among 13 unhealthy
    ones, so at 01:00, where the nearest records are unhealthy, the 06:00 one is used, and with
    max_age_s the request is refused. For every PRN and every 5 min of the day the record chosen
    is healthy and no healthy record has a nearer toe."""
    with pytest.raises(ValueError, match="no healthy ephemeris record for PRN 25"):
        satellite_states(nav_2010, 25, 1590, 345600.0 + 3600.0)
    with pytest.raises(ValueError, match="no ephemeris record for PRN 33"):
        satellite_states(nav_2010, 33, 1590, 345600.0)
    e = nav_2010.ephemerides
    t_1h = 345600.0 + 3600.0
    nearest = np.flatnonzero(e.prn == 1)[np.argmin(np.abs(e.toe[e.prn == 1] - t_1h))]
    assert e.health[nearest] == 63
    index = select_ephemeris(nav_2010, 1, 1590, t_1h)
    assert e.health[index][0] == 0 and e.toe[index][0] == 367200.0
    with pytest.raises(
        ValueError, match="PRN 01: the nearest healthy ephemeris record is 18000 s from"
    ):
        satellite_states(nav_2010, 1, 1590, t_1h, max_age_s=4 * 3600.0)
    e = nav_2010.ephemerides
    t = 345600.0 + np.arange(0.0, 86400.0, 300.0)
    for prn in _healthy_prns(nav_2010):
        index = select_ephemeris(nav_2010, prn, 1590, t)
        assert np.all(e.health[index] == 0)
        assert np.all(e.prn[index] == prn)
        healthy = np.flatnonzero((e.prn == prn) & (e.health == 0))
        ages = np.abs(seconds_between(1590, t[:, None], e.week[healthy], e.toe[healthy]))
        chosen = np.abs(seconds_between(1590, t, e.week[index], e.toe[index]))
        np.testing.assert_array_equal(chosen, ages.min(axis=1))


def test_a_healthy_record_is_chosen_over_a_nearer_unhealthy_one():
    """brdc1830.10n: PRN17 has an unhealthy record (health 63) with toe 489568 s, 32 s before a
    healthy one (toe 489600 s). At t = 489568 s the nearest record is the unhealthy one; the
    healthy record with toe 489600 s is used."""
    nav = read_navigation_file(gnss_path("brdc1830.10n"))
    e = nav.ephemerides
    prn17 = (e.prn == 17) & (e.week == 1590)
    unhealthy = np.flatnonzero(prn17 & (e.health != 0))
    assert e.toe[unhealthy].tolist() == [489568.0]
    index = select_ephemeris(nav, 17, 1590, 489568.0)
    assert e.toe[index][0] == 489600.0 and e.health[index][0] == 0
    p_E, _, _ = satellite_states(nav, 17, 1590, 489568.0)
    p_expected, _, _ = satellite_states(e.subset(index), 17, 1590, 489568.0)
    np.testing.assert_array_equal(p_E, p_expected)
