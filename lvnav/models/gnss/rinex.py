"""Reader of RINEX 2 and RINEX 3 GPS navigation files (broadcast ephemerides).

Supported: RINEX 2.10 / 2.11 GPS navigation files (file type 'N') and RINEX 3.0x navigation
files of system 'G' or mixed 'M' (only the GPS 'G' records are kept; the records of other
systems are skipped whatever their length). Numbers are read by column, as the format defines
them (a data line is 3 characters in RINEX 2, 4 in RINEX 3, then four 19-character fields; the
first line of a record has 22 or 23 characters of satellite and epoch before its three
fields), so fields that run together without a blank are read correctly; the Fortran 'D'
exponent is accepted.

Everything is in the units of the file, which are those of IS-GPS-200 with angles already in
radians: seconds, metres, radians, rad/s. Times are GPS time.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np

from lvnav.models.gnss.gps_time import gps_week_seconds, seconds_between
from lvnav.models.gnss.orbit import check_orbit_records

# Fields of a GPS record, in file order after the satellite / epoch: (name, required).
# Lines 1 to 7 ("broadcast orbit" 1 to 7) carry four fields each.
_ORBIT_FIELDS = (
    ("af0", True), ("af1", True), ("af2", True),
    ("iode", True), ("crs", True), ("delta_n", True), ("m0", True),
    ("cuc", True), ("e", True), ("cus", True), ("sqrt_a", True),
    ("toe", True), ("cic", True), ("omega0", True), ("cis", True),
    ("i0", True), ("crc", True), ("omega", True), ("omega_dot", True),
    ("idot", True), ("codes_on_l2", False), ("week", True), ("l2p_flag", False),
    ("sv_accuracy", True), ("health", True), ("tgd", True), ("iodc", True),
    ("transmission_time", True), ("fit_interval", False), (None, False), (None, False),
)  # fmt: skip

_INTEGER_FIELDS = ("prn", "toc_week", "iode", "week", "health", "iodc")

_HALF_WEEK_S = 302400.0


@dataclasses.dataclass(frozen=True, eq=False)
class EphemerisRecords:
    """GPS broadcast ephemeris records, one numpy array per field, one element per record.

    Records are sorted by PRN, then by toe. Names and units follow IS-GPS-200 Table 20-III and
    the RINEX navigation message (angles in rad, angular rates in rad/s).

    Attributes:
        prn: satellite PRN number (int).
        toc_week: full GPS week of the clock reference time toc (int).
        toc: clock reference time toc, seconds of ``toc_week`` [s].
        af0 [s], af1 [s/s], af2 [s/s^2]: clock polynomial.
        iode: issue of data, ephemeris (int).
        crs, crc [m]: harmonic corrections to the orbit radius.
        delta_n [rad/s]: mean motion difference from the computed value.
        m0 [rad]: mean anomaly at toe.
        cuc, cus [rad]: harmonic corrections to the argument of latitude.
        e [-]: eccentricity.
        sqrt_a [m^(1/2)]: square root of the semi-major axis.
        toe [s]: ephemeris reference time, seconds of ``week``.
        cic, cis [rad]: harmonic corrections to the inclination.
        omega0 [rad]: longitude of the ascending node at the weekly epoch.
        i0 [rad]: inclination at toe.
        omega [rad]: argument of perigee.
        omega_dot [rad/s]: rate of right ascension.
        idot [rad/s]: rate of inclination.
        codes_on_l2, l2p_flag [-]: as in the file (0 when blank).
        week: full GPS week of toe (int). The file's value, resolved to a full week near toc
            if it was given modulo 1024, and moved by one week if it put toe more than half a
            week from toc (an artefact of some files at the week boundary).
        sv_accuracy [m]: URA of the record.
        health: 6-bit SV health (int, 0 = all signals healthy).
        tgd [s]: L1/L2 group delay differential T_GD.
        iodc: issue of data, clock (int).
        transmission_time [s]: transmission time of the message, seconds of the GPS week.
        fit_interval [h]: curve fit interval (0 when blank or unknown).
    """

    prn: np.ndarray
    toc_week: np.ndarray
    toc: np.ndarray
    af0: np.ndarray
    af1: np.ndarray
    af2: np.ndarray
    iode: np.ndarray
    crs: np.ndarray
    delta_n: np.ndarray
    m0: np.ndarray
    cuc: np.ndarray
    e: np.ndarray
    cus: np.ndarray
    sqrt_a: np.ndarray
    toe: np.ndarray
    cic: np.ndarray
    omega0: np.ndarray
    cis: np.ndarray
    i0: np.ndarray
    crc: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray
    idot: np.ndarray
    codes_on_l2: np.ndarray
    week: np.ndarray
    l2p_flag: np.ndarray
    sv_accuracy: np.ndarray
    health: np.ndarray
    tgd: np.ndarray
    iodc: np.ndarray
    transmission_time: np.ndarray
    fit_interval: np.ndarray

    def __len__(self):
        return int(self.prn.size)

    def subset(self, index):
        """The records selected by ``index`` (a boolean mask or integer indices)."""
        return EphemerisRecords(
            **{f.name: getattr(self, f.name)[index] for f in dataclasses.fields(self)}
        )


@dataclasses.dataclass(frozen=True, eq=False)
class NavigationData:
    """The content of a navigation file that the GPS models use.

    Attributes:
        path: the file read (str).
        version: RINEX version (2.10, 2.11, 3.04, ...).
        ephemerides: the GPS records (``EphemerisRecords``).
        ion_alpha: Klobuchar alpha_0..alpha_3 [s, s/semicircle, s/semicircle^2,
            s/semicircle^3], shape (4,), or None if the header has none.
        ion_beta: Klobuchar beta_0..beta_3 [s, s/semicircle, s/semicircle^2, s/semicircle^3],
            shape (4,), or None.
    """

    path: str
    version: float
    ephemerides: EphemerisRecords
    ion_alpha: np.ndarray | None
    ion_beta: np.ndarray | None


class _Source:
    """Where a line came from, for error messages."""

    def __init__(self, path):
        self.path = str(path)

    def error(self, line_number, message):
        return ValueError(f"{self.path}, line {line_number}: {message}")

    def number(self, text, line_number, name, required=True):
        text = text.strip()
        if not text:
            if required:
                raise self.error(line_number, f"missing value of {name}")
            return 0.0
        try:
            value = float(text.replace("D", "E").replace("d", "E"))
        except ValueError:
            raise self.error(line_number, f"cannot read {name} from {text!r}") from None
        if not math.isfinite(value):
            raise self.error(line_number, f"{name} is not a finite number: {text!r}")
        return value

    def integer(self, text, line_number, name):
        try:
            return int(text)
        except ValueError:
            raise self.error(line_number, f"cannot read {name} from {text!r}") from None


def _read_header(lines, source):
    """(version, end-of-header index, ion_alpha, ion_beta) of a navigation file."""
    if not lines or "RINEX VERSION / TYPE" not in lines[0][60:]:
        raise source.error(1, "not a RINEX file (no 'RINEX VERSION / TYPE' on the first line)")
    version = source.number(lines[0][:9], 1, "RINEX version")
    file_type = lines[0][20:21]
    system = lines[0][40:41]
    if version < 3.0:
        if not 2.0 <= version < 3.0 or file_type != "N":
            raise source.error(1, f"not a RINEX 2 GPS navigation file (type {file_type!r})")
    elif version < 4.0:
        if file_type != "N" or system not in ("G", "M"):
            raise source.error(
                1, f"not a RINEX 3 GPS or mixed navigation file ({file_type!r}, {system!r})"
            )
    else:
        raise source.error(1, f"RINEX version {version} is not supported")
    ion_alpha = ion_beta = None
    for index, line in enumerate(lines):
        label = line[60:].strip()
        number = index + 1
        if label == "END OF HEADER":
            return version, index, ion_alpha, ion_beta
        if label == "ION ALPHA":
            ion_alpha = _coefficients(line, 2, source, number, "ION ALPHA")
        elif label == "ION BETA":
            ion_beta = _coefficients(line, 2, source, number, "ION BETA")
        elif label == "IONOSPHERIC CORR" and line[:4] in ("GPSA", "GPSB"):
            values = _coefficients(line, 5, source, number, line[:4])
            if line[:4] == "GPSA":
                ion_alpha = values
            else:
                ion_beta = values
    raise source.error(len(lines), "no 'END OF HEADER'")


def _coefficients(line, start, source, line_number, name):
    return np.array(
        [
            source.number(line[start + 12 * k : start + 12 * (k + 1)], line_number, name)
            for k in range(4)
        ]
    )


def _epoch(line, version, source, line_number):
    """(prn, toc_week, toc) of the first line of a record."""
    if version < 3.0:
        prn = source.integer(line[0:2], line_number, "PRN")
        fields = [line[2:5], line[5:8], line[8:11], line[11:14], line[14:17]]
        second_text = line[17:22]
    else:
        prn = source.integer(line[1:3], line_number, "PRN")
        fields = [line[3:8], line[8:11], line[11:14], line[14:17], line[17:20]]
        second_text = line[20:23]
    year, month, day, hour, minute = (source.integer(text, line_number, "epoch") for text in fields)
    if version < 3.0:
        year += 1900 if year >= 80 else 2000
    second = source.number(second_text, line_number, "epoch seconds")
    try:
        week, seconds = gps_week_seconds(year, month, day, hour, minute, second)
    except ValueError as error:
        raise source.error(line_number, f"bad epoch: {error}") from None
    return prn, week, seconds


def _record(lines, first, version, source):
    """The field values of the GPS record whose first line is ``lines[first]``."""
    lead, width = (3, 19) if version < 3.0 else (4, 19)
    first_lead = 22 if version < 3.0 else 23
    prn, toc_week, toc = _epoch(lines[first], version, source, first + 1)
    values = {"prn": prn, "toc_week": toc_week, "toc": toc}
    for k, (name, required) in enumerate(_ORBIT_FIELDS):
        if k < 3:
            number = first + 1
            start = first_lead + width * k
        else:
            number = first + 1 + (k + 1) // 4
            start = lead + width * ((k + 1) % 4)
        if name is None:
            continue
        line = lines[number - 1].rstrip("\n").ljust(80)
        values[name] = source.number(line[start : start + width], number, name, required)
    return values


def _resolve_week(values):
    """Make ``week`` the full week of toe, close to toc (see ``EphemerisRecords.week``)."""
    week = int(round(values["week"]))
    toc_week = values["toc_week"]
    if abs(week - toc_week) > 1:
        week += 1024 * int(round((toc_week - week) / 1024))
    offset = seconds_between(week, values["toe"], toc_week, values["toc"])
    if offset > _HALF_WEEK_S:
        week -= 1
    elif offset < -_HALF_WEEK_S:
        week += 1
    values["week"] = week


def read_navigation_file(path):
    """Read the GPS broadcast ephemerides and ionospheric coefficients of a RINEX nav file.

    Args:
        path: a RINEX 2.10/2.11 GPS ('N') or RINEX 3.0x GPS/mixed ('G'/'M') navigation file.

    Returns:
        ``NavigationData``; its ``ephemerides`` hold the GPS records sorted by PRN and toe.
        ``ion_alpha`` / ``ion_beta`` come from the RINEX 2 'ION ALPHA' / 'ION BETA' or the
        RINEX 3 'IONOSPHERIC CORR' GPSA / GPSB header lines (None when absent).

    Raises:
        ValueError: naming the file and the line, on any line that cannot be read or a
            number that is not finite (NaN), and the PRN for a record whose orbit cannot be
            evaluated (:func:`lvnav.models.gnss.orbit.check_orbit_records`).
    """
    source = _Source(path)
    with open(path, encoding="ascii", errors="replace") as stream:
        lines = stream.read().splitlines()
    version, end_of_header, ion_alpha, ion_beta = _read_header(lines, source)

    records = []
    record_lines = []
    index = end_of_header + 1
    while index < len(lines):
        line = lines[index]
        if not line.strip():
            index += 1
            continue
        if version < 3.0:
            length = 8
            is_gps = True
        else:
            if line[0] == " ":
                raise source.error(index + 1, "expected the first line of a record")
            length = 1
            while index + length < len(lines) and lines[index + length][:1] == " ":
                if not lines[index + length].strip():
                    break
                length += 1
            is_gps = line[0] == "G"
            if is_gps and length != 8:
                raise source.error(index + 1, f"GPS record has {length} lines instead of 8")
        if index + length > len(lines):
            raise source.error(len(lines), "file ends inside a record")
        if is_gps:
            values = _record(lines, index, version, source)
            _resolve_week(values)
            records.append(values)
            record_lines.append(index + 1)
        index += length

    if not records:
        raise source.error(len(lines), "no GPS ephemeris records")
    names = [f.name for f in dataclasses.fields(EphemerisRecords)]
    columns = {name: np.array([r[name] for r in records], dtype=float) for name in names}
    check_orbit_records(source.path, columns["prn"], columns["e"], columns["sqrt_a"],
                        record_lines)
    for name in _INTEGER_FIELDS:
        columns[name] = np.rint(columns[name]).astype(np.int64)
    toe_time = (columns["week"] - columns["week"].min()) * 604800.0 + columns["toe"]
    order = np.lexsort((toe_time, columns["prn"]))
    ephemerides = EphemerisRecords(**{name: columns[name][order] for name in names})
    return NavigationData(
        path=str(Path(path)),
        version=float(version),
        ephemerides=ephemerides,
        ion_alpha=ion_alpha,
        ion_beta=ion_beta,
    )
