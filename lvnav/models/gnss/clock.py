"""Reader of RINEX clock files (3.00 to 3.04): the 'AS' satellite clock records of GPS.

RINEX clock 3.00 to 3.02 give the clock name in 4 characters (``AS G01  2010 07 01 ...``),
RINEX clock 3.04 in 9 (``AS G01       2021 04 28 ...``), which moves every later field 5
columns to the right; the header labels move from column 61 to column 66. Fields are read by
column. Only the first value of a record, the clock bias, is kept; the continuation line of a
record with more than two values is skipped.

Precise clocks refer, like the broadcast af0/af1/af2, to the L1/L2 P(Y) ionosphere-free
combination, and do not contain the periodic relativistic term (a user adds -2 r.v / c^2).
"""

import dataclasses
import math

import numpy as np

from lvnav.models.gnss._tables import dense_table
from lvnav.models.gnss.gps_time import gps_week_seconds


@dataclasses.dataclass(frozen=True, eq=False)
class PreciseClock:
    """GPS satellite clock biases of a RINEX clock file.

    Attributes:
        path: the file read (str).
        version: RINEX clock version (3.0, 3.04, ...).
        time_system: 'GPS'.
        gps_week: (n_epochs,) full GPS week of each epoch (int).
        gps_seconds: (n_epochs,) seconds of ``gps_week`` [s], GPS time.
        prn: (n_sat,) PRN numbers of the GPS satellites with 'AS' records (int, ascending).
        clock_s: (n_epochs, n_sat) [s], clock bias (satellite time - GPS time), NaN where a
            satellite has no record at an epoch.
    """

    path: str
    version: float
    time_system: str
    gps_week: np.ndarray
    gps_seconds: np.ndarray
    prn: np.ndarray
    clock_s: np.ndarray


def read_rinex_clock(path):
    """Read the GPS satellite clock biases ('AS' records) of a RINEX clock 3.00-3.04 file.

    Args:
        path: the RINEX clock file.

    Returns:
        ``PreciseClock``, epochs as full GPS week and seconds of week (GPS time).

    Raises:
        ValueError: naming the file and line, if a line cannot be read, the file is not a
            RINEX clock file of version 3, or its time system is not GPS.
    """
    path = str(path)

    def error(number, message):
        return ValueError(f"{path}, line {number}: {message}")

    with open(path, encoding="ascii", errors="replace") as stream:
        lines = stream.read().splitlines()
    if not lines or "RINEX VERSION / TYPE" not in lines[0]:
        raise error(1, "not a RINEX file (no 'RINEX VERSION / TYPE' on the first line)")
    try:
        version = float(lines[0][:21].split()[0])
    except (ValueError, IndexError):
        raise error(1, "cannot read the RINEX version") from None
    if not 3.0 <= version < 4.0 or lines[0][20:22].strip() != "C":
        raise error(1, f"not a RINEX clock file of version 3 (version {version})")
    shift = 5 if version >= 3.04 else 0
    label_column = 60 + shift

    time_system = "GPS"
    end_of_header = None
    for index, line in enumerate(lines):
        label = line[label_column:].strip()
        if label == "TIME SYSTEM ID":
            time_system = line[:label_column].strip() or "GPS"
            if time_system != "GPS":
                raise error(index + 1, f"time system {time_system!r} is not supported")
        elif label == "END OF HEADER":
            end_of_header = index
            break
    if end_of_header is None:
        raise error(len(lines), "no 'END OF HEADER'")

    samples = []
    index = end_of_header + 1
    while index < len(lines):
        line = lines[index]
        number = index + 1
        index += 1
        record_type = line[:2]
        if not record_type.strip():
            continue
        if record_type not in ("AR", "AS", "CR", "DR", "MS"):
            raise error(number, f"unknown clock record type {record_type!r}")
        try:
            count = int(line[34 + shift : 37 + shift])
            index += max(0, math.ceil((count - 2) / 4))
            if record_type != "AS" or line[3] != "G":
                continue
            prn = int(line[4:6])
            year, month, day, hour, minute = (
                int(line[start + shift : start + shift + width])
                for start, width in ((8, 4), (12, 3), (15, 3), (18, 3), (21, 3))
            )
            second = float(line[24 + shift : 34 + shift])
            bias_s = float(line[40 + shift : 59 + shift].replace("D", "E"))
            epoch = gps_week_seconds(year, month, day, hour, minute, second)
        except ValueError as exception:
            raise error(number, f"cannot read the clock record: {exception}") from None
        samples.append((epoch, prn, [bias_s]))
    if not samples:
        raise error(len(lines), "no GPS satellite clock ('AS') records")
    gps_week, gps_seconds, prn, table = dense_table(samples, 1)
    return PreciseClock(
        path=path,
        version=version,
        time_system=time_system,
        gps_week=gps_week,
        gps_seconds=gps_seconds,
        prn=prn,
        clock_s=table[:, :, 0],
    )
