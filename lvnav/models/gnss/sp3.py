"""Reader of SP3 precise orbit files (SP3-a to SP3-d), GPS satellites only.

Epoch lines start with '*', position/clock lines with 'P' and the satellite (``G01``; a blank
system letter, as in SP3-a, means GPS). Positions are in km in the file and the clocks in
microseconds; 0.000000 for a position and 999999.999999 for a clock mark missing values. Only
GPS time is accepted (the time system is read from the first '%c' line; SP3-a/b files, without
one, are GPS time by definition). Velocity ('V') and correlation ('EP'/'EV') lines are skipped.

SP3 positions are those of the satellite's centre of mass in the orbit product's terrestrial
frame (IGS05, IGS14, IGS20: aligned with the current WGS 84 realizations at the centimetre
level) at the epoch, in GPS time; broadcast ephemerides give the antenna phase centre.
"""

import dataclasses

import numpy as np

from lvnav.models.gnss._tables import dense_table
from lvnav.models.gnss.gps_time import gps_week_seconds

_MISSING_CLOCK_US = 999999.0


@dataclasses.dataclass(frozen=True, eq=False)
class PreciseOrbit:
    """GPS satellite positions and clocks of an SP3 file.

    Attributes:
        path: the file read (str).
        version: SP3 version letter ('a', 'b', 'c' or 'd').
        time_system: 'GPS'.
        gps_week: (n_epochs,) full GPS week of each epoch (int).
        gps_seconds: (n_epochs,) seconds of ``gps_week`` [s], GPS time.
        prn: (n_sat,) PRN numbers of the GPS satellites found in the file (int, ascending).
        p_E: (n_epochs, n_sat, 3) [m], centre-of-mass positions in E (ECEF), NaN if missing.
        clock_s: (n_epochs, n_sat) [s], satellite clock offsets, NaN if missing.
    """

    path: str
    version: str
    time_system: str
    gps_week: np.ndarray
    gps_seconds: np.ndarray
    prn: np.ndarray
    p_E: np.ndarray
    clock_s: np.ndarray


def _number(text, path, line_number, name):
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{path}, line {line_number}: cannot read {name} from {text!r}") from None


def _integer(text, path, line_number, name):
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"{path}, line {line_number}: cannot read {name} from {text!r}") from None


def read_sp3(path):
    """Read the GPS satellite positions and clocks of an SP3-a/b/c/d file.

    Args:
        path: the SP3 file.

    Returns:
        ``PreciseOrbit`` with positions converted to m and clocks to s (missing values NaN).
        Epochs are given as full GPS week and seconds of week (GPS time).

    Raises:
        ValueError: naming the file and line, if a line cannot be read or the file's time
            system is not GPS.
    """
    path = str(path)
    with open(path, encoding="ascii", errors="replace") as stream:
        lines = stream.read().splitlines()
    if not lines or lines[0][:1] != "#" or lines[0][1:2] not in ("a", "b", "c", "d"):
        raise ValueError(f"{path}, line 1: not an SP3 file (expected '#a' to '#d')")
    version = lines[0][1]
    time_system = "GPS"
    seen_time_system = False
    samples = []
    epoch = None
    for number, line in enumerate(lines, start=1):
        if line.startswith("%c") and not seen_time_system:
            seen_time_system = True
            text = line[9:12].strip()
            if text not in ("GPS", "ccc", ""):
                raise ValueError(
                    f"{path}, line {number}: time system {text!r} is not supported (GPS only)"
                )
        elif line.startswith("*"):
            fields = [line[3:7], line[8:10], line[11:13], line[14:16], line[17:19]]
            year, month, day, hour, minute = (
                _integer(text, path, number, "epoch") for text in fields
            )
            second = _number(line[20:31], path, number, "epoch seconds")
            try:
                epoch = gps_week_seconds(year, month, day, hour, minute, second)
            except ValueError as error:
                raise ValueError(f"{path}, line {number}: bad epoch: {error}") from None
        elif line.startswith("P") and line[1:2] in ("G", " "):
            if epoch is None:
                raise ValueError(f"{path}, line {number}: position line before the first epoch")
            prn = _integer(line[2:4], path, number, "satellite")
            xyz_km = [
                _number(line[4 + 14 * k : 18 + 14 * k], path, number, "position") for k in range(3)
            ]
            clock_text = line[46:60].strip()
            clock_us = _number(clock_text, path, number, "clock") if clock_text else np.nan
            p = np.array(xyz_km) * 1e3
            if np.all(p == 0.0):
                p[:] = np.nan
            clock_s = np.nan if not clock_us < _MISSING_CLOCK_US else clock_us * 1e-6
            samples.append((epoch, prn, [*p, clock_s]))
        elif line.startswith("EOF"):
            break
    if not samples:
        raise ValueError(f"{path}, line {len(lines)}: no GPS position records")
    gps_week, gps_seconds, prn, table = dense_table(samples, 4)
    return PreciseOrbit(
        path=path,
        version=version,
        time_system=time_system,
        gps_week=gps_week,
        gps_seconds=gps_seconds,
        prn=prn,
        p_E=table[:, :, :3],
        clock_s=table[:, :, 3],
    )
