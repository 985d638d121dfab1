"""Tests of the SP3 reader against the values printed in real SP3-c and SP3-d files.

References (tests/data/gnss/README.md): igs15904.sp3 (IGS final, SP3-c, 2010-07-01, 15 min,
96 epochs), COD0MGXFIN_20211180000_01D_05M_ORB.SP3 (CODE MGEX final, SP3-d, multi-GNSS,
2021-04-28 18:00 to 04-29 00:00, 5 min, 73 epochs) and COD0OPSRAP_20230730000_01D_05M_ORB.SP3.
"""

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.models.gnss import read_sp3


def test_sp3c_igs_final():
    """igs15904.sp3: 96 epochs from GPS week 1590, 345600 s, every 900 s; G01-G32; the first
    position lines as printed, km -> m and microseconds -> s; 999999.999999 -> NaN."""
    orbit = read_sp3(gnss_path("igs15904.sp3"))
    assert orbit.version == "c" and orbit.time_system == "GPS"
    assert orbit.p_E.shape == (96, 32, 3) and orbit.clock_s.shape == (96, 32)
    np.testing.assert_array_equal(orbit.prn, np.arange(1, 33))
    assert np.all(orbit.gps_week == 1590)
    np.testing.assert_array_equal(orbit.gps_seconds, 345600.0 + 900.0 * np.arange(96))
    # PG01  18392.619117   7490.690408 -17846.346485 999999.999999
    np.testing.assert_allclose(
        orbit.p_E[0, 0], [18392619.117, 7490690.408, -17846346.485], atol=1e-6
    )
    assert np.isnan(orbit.clock_s[0, 0])
    # PG02 -14889.160729  -5131.952946 -21416.801336    269.108429
    np.testing.assert_allclose(
        orbit.p_E[0, 1], [-14889160.729, -5131952.946, -21416801.336], atol=1e-6
    )
    assert orbit.clock_s[0, 1] == pytest.approx(269.108429e-6, rel=1e-15)
    radius = np.linalg.norm(orbit.p_E, axis=2)
    assert np.all((radius > 2.55e7) & (radius < 2.75e7))  # a = 26560 km, e up to 0.02


def test_sp3d_multi_gnss_keeps_gps():
    """COD0MGXFIN...ORB.SP3 (SP3-d, 116 satellites of 5 systems, header announcing 289 epochs):
    the 31 GPS satellites (no G11) at the 73 epochs the file holds."""
    orbit = read_sp3(gnss_path("COD0MGXFIN_20211180000_01D_05M_ORB.SP3"))
    assert orbit.version == "d"
    assert orbit.p_E.shape == (73, 31, 3)
    assert 11 not in orbit.prn and orbit.prn.max() == 32
    assert (orbit.gps_week[0], orbit.gps_seconds[0]) == (2155, 324000.0)
    assert (orbit.gps_week[-1], orbit.gps_seconds[-1]) == (2155, 345600.0)
    np.testing.assert_allclose(
        orbit.p_E[0, 0], [13287682.546, -15491926.575, 16545690.647], atol=1e-6
    )
    assert orbit.clock_s[0, 0] == pytest.approx(703.963460e-6, rel=1e-15)


def test_non_gps_time_system_is_refused(tmp_path):
    """An SP3 file in UTC is refused, naming the '%c' line."""
    lines = gnss_path("COD0OPSRAP_20230730000_01D_05M_ORB.SP3").read_text().splitlines()
    number = next(k for k, line in enumerate(lines) if line.startswith("%c"))
    lines[number] = lines[number][:9] + "UTC" + lines[number][12:]
    path = tmp_path / "utc.sp3"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"utc\.sp3, line {number + 1}: time system 'UTC'"):
        read_sp3(path)


def test_bad_position_names_file_and_line(tmp_path):
    """A corrupted position raises ValueError naming the file and line."""
    lines = gnss_path("COD0OPSRAP_20230730000_01D_05M_ORB.SP3").read_text().splitlines()
    number = next(k for k, line in enumerate(lines) if line.startswith("PG05"))
    lines[number] = lines[number][:10] + "x" + lines[number][11:]
    path = tmp_path / "bad.sp3"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"bad\.sp3, line {number + 1}: cannot read position"):
        read_sp3(path)
