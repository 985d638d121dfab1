"""Tests of the YUMA / SEM almanac readers and of the almanac satellite states.

References: yuma377.txt (YUMA almanac, week 377 mod 1024 = 1401, toa 319488 s) and sem387.txt
(SEM almanac, week 387 mod 1024 = 1411, toa 589824 s), tests/data/gnss/README.md; the closed
forms of the Keplerian orbit: r = a (1 - e cos E) with Kepler's equation, the period
2 pi sqrt(a^3 / mu), a(1 - e) <= r <= a(1 + e); the central finite difference of positions.
"""

import dataclasses
import shutil

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.models.gnss import (
    MU,
    OMEGA_DOT_E,
    PI,
    almanac_states,
    read_almanac,
    resolve_almanac_week,
    solve_kepler,
)


@pytest.fixture(scope="module")
def yuma():
    return read_almanac(gnss_path("yuma377.txt"), reference_gps_week=1401)


@pytest.fixture(scope="module")
def sem():
    return read_almanac(gnss_path("sem387.txt"))


def _row(almanac, prn):
    return int(np.flatnonzero(almanac.prn == prn)[0])


def test_yuma_values_as_printed(yuma):
    """yuma377.txt: 30 records (no PRN 12); PRN-01 and PRN-31 fields exactly as printed;
    PRN-05 and PRN-15 have health 063; week 377 resolves to 1401 near the reference week."""
    assert len(yuma) == 30 and 12 not in yuma.prn
    k = _row(yuma, 1)
    expected = {
        "health": 0, "e": 0.6597995758e-002, "toa": 319488.0, "i0": 0.9893061549,
        "omega_dot": -0.7508884204e-008, "sqrt_a": 5153.683594, "omega0": -0.5644326501e000,
        "omega": -1.781409342, "m0": 0.4668447322e000, "af0": 0.8964538574e-004,
        "af1": 0.3637978807e-011, "week": 377, "full_week": 1401,
    }  # fmt: skip
    for name, value in expected.items():
        assert getattr(yuma, name)[k] == value, name
    k = _row(yuma, 31)
    assert yuma.e[k] == 0.5969047546e-002
    assert yuma.m0[k] == -0.5736043272e000
    assert yuma.af0[k] == -0.4386901855e-004
    assert yuma.health[_row(yuma, 5)] == 63 and yuma.health[_row(yuma, 15)] == 63


def test_sem_values_as_printed(sem):
    """sem387.txt: 30 records (no PRN 15), week 387 and toa 589824 s of the header; PRN 1 and
    PRN 4 as printed, semicircles times pi, the inclination 0.30 semicircles plus the offset;
    PRN 4 has health 63. Without a reference week, full_week is -1."""
    assert len(sem) == 30 and 15 not in sem.prn
    assert np.all(sem.week == 387) and np.all(sem.toa == 589824.0)
    assert np.all(sem.full_week == -1)
    k = _row(sem, 1)
    assert (sem.svn[k], sem.ura_index[k], sem.health[k], sem.config[k]) == (32, 0, 0, 9)
    assert sem.e[k] == 0.67005157470703e-0002
    assert sem.i0[k] == (0.30 + 0.14945983886719e-0001) * PI
    assert sem.omega_dot[k] == -0.24774635676295e-0008 * PI
    assert sem.sqrt_a[k] == 0.51536845703125e0004
    assert sem.omega0[k] == -0.57885289192200e0000 * PI
    assert sem.omega[k] == -0.55991351604462e0000 * PI
    assert sem.m0[k] == -0.51991939544678e0000 * PI
    assert sem.af0[k] == 0.10395050048828e-0003
    assert sem.af1[k] == 0.36379788070917e-0011
    k = _row(sem, 4)
    assert (sem.svn[k], sem.ura_index[k], sem.health[k]) == (34, 15, 63)
    assert sem.i0[k] == (0.30 + 0.13942718505859e-0002) * PI
    assert np.all(np.abs(np.rad2deg(sem.i0) - 55.0) < 4.0)  # PRN 11 (SVN 46): 51.25 deg


def test_format_is_detected_from_content(tmp_path, yuma, sem):
    """The format comes from the content, not the file name."""
    shutil.copy(gnss_path("yuma377.txt"), tmp_path / "a.alm")
    shutil.copy(gnss_path("sem387.txt"), tmp_path / "b.alm")
    np.testing.assert_array_equal(read_almanac(tmp_path / "a.alm").e, yuma.e)
    np.testing.assert_array_equal(read_almanac(tmp_path / "b.alm").i0, sem.i0)


def test_bad_almanac_names_file_and_line(tmp_path):
    """A corrupted value raises ValueError naming the file and line."""
    lines = gnss_path("yuma377.txt").read_text().splitlines()
    lines[3] = "Eccentricity:               0.65979957X8E-002"
    (tmp_path / "bad.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"bad\.txt, line 4: cannot read e"):
        read_almanac(tmp_path / "bad.txt")
    lines = gnss_path("sem387.txt").read_text().splitlines()
    del lines[6]
    (tmp_path / "bad.sem").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"bad\.sem, line \d+: .* SEM records"):
        read_almanac(tmp_path / "bad.sem")


def test_radius_at_toa_is_the_closed_form(yuma, sem):
    """At t = toa, |p_E| = a (1 - e cos E) with E from Kepler's equation M0 = E - e sin E."""
    for almanac, week in ((yuma, 1401), (sem, 1411)):
        healthy = almanac.subset(almanac.health == 0)
        p_E, _, _ = almanac_states(healthy, healthy.prn, week, healthy.toa)
        E = solve_kepler(healthy.m0, healthy.e)
        np.testing.assert_allclose(np.abs(E - healthy.e * np.sin(E) - healthy.m0), 0, atol=1e-12)
        a = healthy.sqrt_a**2
        np.testing.assert_allclose(
            np.linalg.norm(p_E, axis=1), a * (1 - healthy.e * np.cos(E)), rtol=0, atol=1e-6
        )


def test_period_and_radius_bounds(yuma):
    """Over one period T = 2 pi sqrt(a^3 / mu): the radius stays in [a(1 - e), a(1 + e)] and
    reaches both ends; after T the position, seen in a frame turning with the node
    (Omega-dot - Omega-dot_e), is where it started (to 1 mm)."""
    for k in np.flatnonzero(yuma.health == 0)[:6]:
        prn = int(yuma.prn[k])
        a = yuma.sqrt_a[k] ** 2
        e = yuma.e[k]
        period = 2 * np.pi * np.sqrt(a**3 / MU)
        assert 43000.0 < period < 43160.0  # half a sidereal day, 43082 s
        t = yuma.toa[k] + np.linspace(0.0, period, 2001)
        p_E, _, _ = almanac_states(yuma, prn, 1401, t)
        r = np.linalg.norm(p_E, axis=1)
        assert np.all(r >= a * (1 - e) - 1e-6) and np.all(r <= a * (1 + e) + 1e-6)
        assert r.min() < a * (1 - e) + 1.0 and r.max() > a * (1 + e) - 1.0
        angle = (yuma.omega_dot[k] - OMEGA_DOT_E) * period
        c, s = np.cos(angle), np.sin(angle)
        p_back = np.array([c * p_E[-1, 0] + s * p_E[-1, 1], -s * p_E[-1, 0] + c * p_E[-1, 1]])
        np.testing.assert_allclose(p_back, p_E[0, :2], rtol=0, atol=1e-3)
        assert abs(p_E[-1, 2] - p_E[0, 2]) < 1e-3


def test_almanac_velocity_is_the_derivative_of_position(sem):
    """Analytic velocity vs central difference (h = 0.5 s), over a day: below 1 mm/s."""
    t = sem.toa[0] + np.linspace(-43200.0, 43200.0, 49)
    for prn in (1, 2, 3, 31):
        p_plus, _, _ = almanac_states(sem, prn, 1411, t + 0.5)
        p_minus, _, _ = almanac_states(sem, prn, 1411, t - 0.5)
        _, v_E, _ = almanac_states(sem, prn, 1411, t)
        assert np.max(np.linalg.norm(v_E - (p_plus - p_minus) / 1.0, axis=1)) < 1e-3


def test_week_resolution_and_clock(sem):
    """The 10-bit week resolves near the requested full week (the same instant written in
    week 1411 or 1412 gives the same state), a known full_week is used as is; the clock is
    af0 + af1 tk + F e sqrt_a sin E, and af0 + af1 tk with include_relativity=False
    (IS-GPS-200 20.3.3.5.2.3)."""
    np.testing.assert_array_equal(resolve_almanac_week(sem, 1411), 1411)
    np.testing.assert_array_equal(resolve_almanac_week(sem, 1411 + 1024 * 2), 1411 + 2048)
    k = _row(sem, 2)
    tk = 5000.0
    t = sem.toa[k] + tk
    a = almanac_states(sem, 2, 1411, t)
    b = almanac_states(sem, 2, 1412, t - 604800.0)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    _, _, plain = almanac_states(sem, 2, 1411, t, include_relativity=False)
    np.testing.assert_allclose(plain, sem.af0[k] + sem.af1[k] * tk, rtol=0, atol=1e-18)
    assert abs(a[2][0] - plain[0]) > 1e-9  # e = 0.0089: the relativistic term is ~ 20 ns
    # A known full week is used as is: 1024 weeks later is another instant.
    known = dataclasses.replace(sem, full_week=np.full(len(sem), 1411))
    p_known, _, _ = almanac_states(known, 2, 1411 + 1024, t)
    assert np.linalg.norm(p_known - a[0]) > 1e3


def test_unhealthy_almanac_records(sem):
    """SEM PRN 4 (health 63) is refused unless require_healthy=False; a PRN absent is refused."""
    with pytest.raises(ValueError, match="no healthy almanac record for PRN 04"):
        almanac_states(sem, 4, 1411, 589824.0)
    p_E, _, _ = almanac_states(sem, 4, 1411, 589824.0, require_healthy=False)
    assert 2.5e7 < np.linalg.norm(p_E) < 2.7e7
    with pytest.raises(ValueError, match="no almanac record for PRN 15"):
        almanac_states(sem, 15, 1411, 589824.0, require_healthy=False)


def test_scalar_request_shape(sem):
    """A scalar request gives n = 1."""
    p_E, v_E, clock = almanac_states(sem, 1, 1411, 589824.0)
    assert p_E.shape == (1, 3) and v_E.shape == (1, 3) and clock.shape == (1,)


def test_almanac_value_that_is_not_finite_or_cannot_be_flown(tmp_path):
    """NaN in an almanac, or an eccentricity outside [0, 1), names the file, line and PRN."""
    lines = gnss_path("sem387.txt").read_text().splitlines()
    first_e = lines[6]
    lines[6] = " nan" + first_e[first_e.index("E-0002") + 6:]
    (tmp_path / "nan.sem").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"nan\.sem, line 7: SEM value is not a finite number"):
        read_almanac(tmp_path / "nan.sem")
    lines[6] = " 0.15E+0001" + first_e[first_e.index("E-0002") + 6:]
    (tmp_path / "e.sem").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"e\.sem, line 4: PRN 01, the record of this line: "
                                         r"eccentricity 1\.5 outside"):
        read_almanac(tmp_path / "e.sem")
    lines = gnss_path("yuma377.txt").read_text().splitlines()
    lines[3] = "Eccentricity:               nan"
    (tmp_path / "nan.yuma").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"nan\.yuma, line 4: e is not a finite number"):
        read_almanac(tmp_path / "nan.yuma")
