"""Tests of the RINEX 2 / 3 navigation-file reader against the values printed in real files.

References: brdc1820.10n (IGS merged RINEX 2 GPS navigation file of 2010-07-01) and
BRDM00DLR_S_20230730000_01D_MN.rnx (DLR merged RINEX 3.04 mixed navigation file of
2023-03-14), described in tests/data/gnss/README.md.
"""

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.models.gnss import read_navigation_file


@pytest.fixture(scope="module")
def rinex2():
    return read_navigation_file(gnss_path("brdc1820.10n"))


@pytest.fixture(scope="module")
def rinex3():
    return read_navigation_file(gnss_path("BRDM00DLR_S_20230730000_01D_MN.rnx"))


def test_rinex2_header(rinex2):
    """brdc1820.10n: 'ION ALPHA' / 'ION BETA' as printed, with the D exponent."""
    assert rinex2.version == 2.0
    np.testing.assert_array_equal(
        rinex2.ion_alpha, [0.4657e-08, 0.1490e-07, -0.5960e-07, -0.1192e-06]
    )
    np.testing.assert_array_equal(rinex2.ion_beta, [0.8192e05, 0.8192e05, -0.6554e05, -0.5243e06])


def test_rinex2_first_record_as_printed(rinex2):
    """brdc1820.10n, the PRN 1 record of 2010-07-01 00:00:00 (the file's first): every field as
    printed, including af0 / af1 that run together without a blank after the epoch."""
    e = rinex2.ephemerides
    assert len(e) == 421
    k = 0
    assert e.prn[k] == 1
    assert (e.toc_week[k], e.toc[k]) == (1590, 345600.0)  # Thursday 2010-07-01 00:00 GPST
    expected = {
        "af0": -0.136290676892e-03, "af1": -0.397903932026e-11, "af2": 0.0,
        "iode": 63, "crs": -0.897500000000e02, "delta_n": 0.468055210664e-08,
        "m0": -0.307674634178e01, "cuc": -0.476092100143e-05, "e": 0.483528291807e-02,
        "cus": 0.545941293240e-05, "sqrt_a": 0.515480139732e04, "toe": 0.345600000000e06,
        "cic": 0.558793544769e-08, "omega0": 0.292603518708e01, "cis": -0.931322574615e-07,
        "i0": 0.965451250348e00, "crc": 0.278437500000e03, "omega": 0.884778937154e00,
        "omega_dot": -0.813998192006e-08, "idot": -0.171792870148e-09, "codes_on_l2": 1.0,
        "week": 1590, "l2p_flag": 0.0, "sv_accuracy": 2.0, "health": 63,
        "tgd": -0.190921127796e-07, "iodc": 63, "transmission_time": 0.341670000000e06,
        "fit_interval": 0.0,
    }  # fmt: skip
    for name, value in expected.items():
        assert getattr(e, name)[k] == value, name


def test_rinex2_records_sorted_and_typed(rinex2):
    """Records are sorted by PRN then toe; integer fields are integers."""
    e = rinex2.ephemerides
    t = e.week * 604800.0 + e.toe
    assert np.all(np.diff(e.prn) >= 0)
    same = np.diff(e.prn) == 0
    assert np.all(np.diff(t)[same] >= 0)
    for name in ("prn", "iode", "iodc", "health", "week", "toc_week"):
        assert getattr(e, name).dtype.kind == "i"
    assert set(np.unique(e.prn)) == set(range(1, 33))


def test_rinex3_mixed_file_keeps_gps_records_only(rinex3):
    """BRDM00DLR...MN.rnx: the G01 and G02 records (3 each) among R, E, C, J, I, S records of
    other lengths; 'IONOSPHERIC CORR' GPSA / GPSB as printed."""
    e = rinex3.ephemerides
    assert rinex3.version == 3.04
    np.testing.assert_array_equal(e.prn, [1, 1, 1, 2, 2, 2])
    np.testing.assert_array_equal(rinex3.ion_alpha, [2.6077e-08, 7.4506e-09, -1.1921e-07, 0.0])
    np.testing.assert_array_equal(rinex3.ion_beta, [1.2902e05, 0.0, -2.6214e05, 1.3107e05])
    # G02 2023 03 14 00 00 00, as printed.
    k = 3
    assert (e.toc_week[k], e.toc[k]) == (2253, 172800.0)
    assert e.af0[k] == -6.145345978439e-04
    assert e.af1[k] == 2.842170943040e-12
    assert e.sqrt_a[k] == 5.153684988022e03
    assert e.omega[k] == -1.318263137694e00
    assert e.tgd[k] == -1.769512891769e-08
    assert e.iodc[k] == 9
    assert e.transmission_time[k] == 1.656180000000e05
    assert e.fit_interval[k] == 4.0


def _write(tmp_path, name, lines):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


def _brdc_lines():
    return gnss_path("brdc1820.10n").read_text(encoding="ascii").splitlines()


def test_bad_field_names_file_and_line(tmp_path):
    """A corrupted number raises ValueError with the file name and the 1-based line number."""
    lines = _brdc_lines()
    # Line 12 is broadcast orbit 3 of the first record (toe, cic, omega0, cis).
    lines[11] = lines[11][:3] + " 0.3456000000X0D+06" + lines[11][22:]
    path = _write(tmp_path, "bad.10n", lines[:40])
    with pytest.raises(ValueError, match=r"bad\.10n, line 12: cannot read toe"):
        read_navigation_file(path)


def test_truncated_record_and_missing_field(tmp_path):
    """A record cut short, or a required field left blank, is an error naming the line."""
    lines = _brdc_lines()
    path = _write(tmp_path, "short.10n", lines[: 8 + 8 + 5])
    with pytest.raises(ValueError, match=r"short\.10n, line 21: file ends inside a record"):
        read_navigation_file(path)
    blank = list(lines[:16])
    blank[10] = blank[10][:60] + " " * 19  # sqrt_a of the first record, on line 11
    path = _write(tmp_path, "blank.10n", blank)
    with pytest.raises(ValueError, match=r"blank\.10n, line 11: missing value of sqrt_a"):
        read_navigation_file(path)


def test_not_a_navigation_file(tmp_path):
    """An SP3 file or an observation header is refused at line 1."""
    with pytest.raises(ValueError, match=r"igs15904\.sp3, line 1"):
        read_navigation_file(gnss_path("igs15904.sp3"))
    header = "     2.11           OBSERVATION DATA    G (GPS)             RINEX VERSION / TYPE"
    path = _write(tmp_path, "obs.10o", [header])
    with pytest.raises(ValueError, match=r"obs\.10o, line 1: not a RINEX 2 GPS navigation"):
        read_navigation_file(path)


def test_rinex3_gps_record_of_wrong_length(tmp_path):
    """A RINEX 3 GPS record with a missing line is refused, naming its first line."""
    lines = gnss_path("BRDM00DLR_S_20230730000_01D_MN.rnx").read_text().splitlines()
    first = next(k for k, line in enumerate(lines) if line.startswith("G01"))
    del lines[first + 7]
    path = _write(tmp_path, "cut.rnx", lines)
    with pytest.raises(ValueError, match=rf"cut\.rnx, line {first + 1}: GPS record has 7 lines"):
        read_navigation_file(path)


@pytest.mark.parametrize("text", ["                nan", "                NaN",
                                  "               +inf"])
def test_a_number_that_is_not_finite_names_file_and_line(tmp_path, text):
    """NaN (or an infinity) in a field was read silently; it is an error naming the field."""
    lines = _brdc_lines()
    # Line 11 is broadcast orbit 2 of the first record (cuc, e, cus, sqrt_a).
    lines[10] = lines[10][:22] + text + lines[10][41:]
    path = _write(tmp_path, "nan.10n", lines[:40])
    with pytest.raises(ValueError, match=r"nan\.10n, line 11: e is not a finite number"):
        read_navigation_file(path)


@pytest.mark.parametrize(("text", "problem"), [
    (" 0.150000000000D+01", r"eccentricity 1\.5 outside \[0, 1\)"),
    ("-0.100000000000D-01", r"eccentricity -0\.01 outside \[0, 1\)"),
])
def test_an_orbit_kepler_cannot_solve_names_file_prn_and_record(tmp_path, text, problem):
    lines = _brdc_lines()
    lines[10] = lines[10][:22] + text + lines[10][41:]
    path = _write(tmp_path, "ecc.10n", lines[:40])
    with pytest.raises(ValueError, match=rf"ecc\.10n, line 9: PRN 01, the record of this "
                                         rf"line: {problem}"):
        read_navigation_file(path)


def test_a_record_whose_kepler_iteration_fails_is_named(tmp_path, monkeypatch):
    """The reader tries each record's Kepler's equation over a revolution: one that does not
    converge (here: an iteration cut to one step) names the file, the PRN and the record."""
    from lvnav.models.gnss import orbit

    monkeypatch.setattr(orbit, "_KEPLER_MAX_ITERATIONS", 1)
    path = _write(tmp_path, "one.10n", _brdc_lines()[:24])
    with pytest.raises(ValueError, match=r"one\.10n, line 9: PRN 01, the record of this line: "
                                         r"Kepler's equation does not converge"):
        read_navigation_file(path)
