"""Tests of the RINEX clock reader against the values printed in real 3.00 and 3.04 files.

References (tests/data/gnss/README.md): igs15904.clk (IGS final clocks, RINEX clock 3.00,
2010-07-01 00:00-00:55 GPST, 5 min) and COD0MGXFIN_20211180000_01D_30S_CLK.CLK (CODE MGEX final
clocks, RINEX clock 3.04 with 9-character clock names, 2021-04-28 19:30-20:30 GPST, 30 s).
"""

import numpy as np
import pytest
from conftest import gnss_path

from lvnav.models.gnss import read_rinex_clock


def test_rinex_clock_300():
    """igs15904.clk: 12 epochs, 30 GPS satellites (no G01, G25); values as printed:
    'AS G02  2010 07 01 00 00  0.000000  2    2.691084288582e-04  1.507490528240e-11'."""
    clock = read_rinex_clock(gnss_path("igs15904.clk"))
    assert clock.version == 3.0 and clock.time_system == "GPS"
    assert clock.clock_s.shape == (12, 30)
    assert 1 not in clock.prn and 25 not in clock.prn
    np.testing.assert_array_equal(clock.gps_seconds, 345600.0 + 300.0 * np.arange(12))
    assert np.all(clock.gps_week == 1590)
    assert clock.clock_s[0, 0] == 2.691084288582e-04
    assert not np.any(np.isnan(clock.clock_s))


def test_rinex_clock_304():
    """COD0MGXFIN...CLK.CLK: the 'AS' lines of the header (station names 'ASCG00SHN', 'ASPA00USA'
    in 'SOLN STA NAME / NUM') are not records; 121 epochs at 30 s, 31 GPS satellites; values as
    printed: 'AS G01       2021 04 28 19 30  0.000000  2    0.703906926273E-03 ...'."""
    clock = read_rinex_clock(gnss_path("COD0MGXFIN_20211180000_01D_30S_CLK.CLK"))
    assert clock.version == 3.04 and clock.time_system == "GPS"
    assert clock.clock_s.shape == (121, 31)
    np.testing.assert_array_equal(clock.gps_seconds, 329400.0 + 30.0 * np.arange(121))
    assert clock.prn[0] == 1 and clock.clock_s[0, 0] == 0.703906926273e-03
    assert clock.clock_s[0, 1] == -0.599721550314e-03
    assert not np.any(np.isnan(clock.clock_s))


def test_bad_clock_record_names_file_and_line(tmp_path):
    """A corrupted clock value raises ValueError naming the file and line."""
    lines = gnss_path("igs15904.clk").read_text().splitlines()
    number = next(k for k, line in enumerate(lines) if line.startswith("AS G05"))
    lines[number] = lines[number][:45] + "?" + lines[number][46:]
    path = tmp_path / "bad.clk"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"bad\.clk, line {number + 1}: cannot read"):
        read_rinex_clock(path)
