"""GPS almanacs: YUMA and SEM readers, and satellite states from almanac records.

YUMA (the text almanac of the US Coast Guard / GPS operations) gives angles in radians and the
full inclination; SEM gives angles in semicircles and the inclination as an offset from 0.30
semicircles (54 deg). Both give the 10-bit GPS week (modulo 1024); ``read_almanac`` keeps it as
written in ``week`` and, given a reference week, resolves the full week in ``full_week``.

The states use the algorithm of the broadcast ephemeris (IS-GPS-200 20.3.3.5.2.3 and Table
20-IV) with the terms the almanac does not carry (delta-n, IDOT, the six harmonic corrections,
af2) equal to zero.
"""

import dataclasses
import math
import re

import numpy as np

from lvnav.models.gnss.constants import PI
from lvnav.models.gnss.gps_time import seconds_between
from lvnav.models.gnss.orbit import check_orbit_records, keplerian_states

SEM_INCLINATION_REFERENCE_SEMICIRCLES = 0.30
"""[semicircles] SEM inclinations are offsets from this value (0.30 semicircles = 54 deg)."""

_WEEK_ROLLOVER = 1024


@dataclasses.dataclass(frozen=True, eq=False)
class AlmanacRecords:
    """GPS almanac records, one numpy array per field, one element per satellite.

    Attributes:
        prn: PRN number (int).
        health: SV health as written (int; YUMA and SEM: 0 = healthy, 63 = unhealthy).
        e: eccentricity [-].
        toa: almanac reference time, seconds of the almanac week [s].
        i0: inclination [rad] (for SEM, 0.30 semicircles plus the file's offset).
        omega_dot: rate of right ascension [rad/s].
        sqrt_a: square root of the semi-major axis [m^(1/2)].
        omega0: longitude of the ascending node at the weekly epoch [rad].
        omega: argument of perigee [rad].
        m0: mean anomaly at toa [rad].
        af0: clock bias [s].
        af1: clock drift [s/s].
        week: almanac week as written in the file, modulo 1024 (int).
        full_week: full GPS week of toa (int), or -1 when it was not resolved (then
            ``almanac_states`` resolves it near the week it is asked for).
        svn: space vehicle number (SEM only; -1 otherwise).
        ura_index: URA index (SEM only; -1 otherwise).
        config: satellite configuration code (SEM only; -1 otherwise).
    """

    prn: np.ndarray
    health: np.ndarray
    e: np.ndarray
    toa: np.ndarray
    i0: np.ndarray
    omega_dot: np.ndarray
    sqrt_a: np.ndarray
    omega0: np.ndarray
    omega: np.ndarray
    m0: np.ndarray
    af0: np.ndarray
    af1: np.ndarray
    week: np.ndarray
    full_week: np.ndarray
    svn: np.ndarray
    ura_index: np.ndarray
    config: np.ndarray

    def __len__(self):
        return int(self.prn.size)

    def subset(self, index):
        """The records selected by ``index`` (a boolean mask or integer indices)."""
        return AlmanacRecords(
            **{f.name: getattr(self, f.name)[index] for f in dataclasses.fields(self)}
        )


_INTEGER_FIELDS = ("prn", "health", "week", "full_week", "svn", "ura_index", "config")

_YUMA_LABELS = (
    ("id", "prn"),
    ("health", "health"),
    ("eccentricity", "e"),
    ("time of applicability", "toa"),
    ("orbital inclination", "i0"),
    ("rate of right ascen", "omega_dot"),
    ("sqrt(a)", "sqrt_a"),
    ("right ascen at week", "omega0"),
    ("argument of perigee", "omega"),
    ("mean anom", "m0"),
    ("af0", "af0"),
    ("af1", "af1"),
    ("week", "week"),
)


def _error(path, number, message):
    return ValueError(f"{path}, line {number}: {message}")


def _number(text, path, number, name):
    try:
        value = float(text)
    except ValueError:
        raise _error(path, number, f"cannot read {name} from {text!r}") from None
    if not math.isfinite(value):
        raise _error(path, number, f"{name} is not a finite number: {text!r}")
    return value


def _read_yuma(lines, path):
    records = []
    current = None
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text:
            continue
        if text.startswith("*"):
            current = {"_line": number}
            records.append(current)
            continue
        if current is None or ":" not in text:
            raise _error(path, number, f"unexpected line {text!r} in a YUMA almanac")
        label, value = (part.strip() for part in text.split(":", 1))
        label = label.lower()
        for prefix, name in _YUMA_LABELS:
            if label.startswith(prefix):
                current[name] = _number(value, path, number, name)
                break
        else:
            raise _error(path, number, f"unknown YUMA field {label!r}")
    wanted = [name for _, name in _YUMA_LABELS]
    for record in records:
        missing = [name for name in wanted if name not in record]
        if missing:
            raise _error(path, record["_line"], f"YUMA record lacks {', '.join(missing)}")
        record.update(svn=-1, ura_index=-1, config=-1)
    return records


def _read_sem(lines, path):
    content = [(number, line.split()) for number, line in enumerate(lines, start=1)]
    content = [(number, tokens) for number, tokens in content if tokens]
    if len(content) < 2:
        raise _error(path, len(lines), "too short for a SEM almanac")
    count = int(_number(content[0][1][0], path, content[0][0], "number of records"))
    number, tokens = content[1]
    if len(tokens) != 2:
        raise _error(path, number, "expected the week and the time of applicability")
    week = _number(tokens[0], path, number, "week")
    toa = _number(tokens[1], path, number, "time of applicability")
    body = content[2:]
    if len(body) != 8 * count:
        raise _error(
            path,
            body[-1][0] if body else number,
            f"{len(body)} data lines for {count} SEM records (8 lines each)",
        )
    records = []
    for k in range(count):
        block = body[8 * k : 8 * (k + 1)]
        sizes = [len(tokens) for _, tokens in block]
        if sizes != [1, 1, 1, 3, 3, 3, 1, 1]:
            raise _error(path, block[0][0], "malformed SEM record")
        values = [
            _number(token, path, line_number, "SEM value")
            for line_number, tokens in block
            for token in tokens
        ]
        prn, svn, ura, e, di, omega_dot, sqrt_a, omega0, omega, m0, af0, af1, health, config = (
            values
        )
        records.append(
            dict(
                prn=prn,
                svn=svn,
                ura_index=ura,
                e=e,
                i0=(SEM_INCLINATION_REFERENCE_SEMICIRCLES + di) * PI,
                omega_dot=omega_dot * PI,
                sqrt_a=sqrt_a,
                omega0=omega0 * PI,
                omega=omega * PI,
                m0=m0 * PI,
                af0=af0,
                af1=af1,
                health=health,
                config=config,
                week=week,
                toa=toa,
                _line=block[0][0],
            )
        )
    return records


def _is_yuma(lines):
    return any(re.match(r"\s*\*+.*almanac", line, re.IGNORECASE) for line in lines[:5]) or any(
        line.strip().lower().startswith("id:") for line in lines[:5]
    )


def read_almanac(path, reference_gps_week=None):
    """Read a YUMA or a SEM almanac, the format recognized from the content.

    Args:
        path: the almanac file.
        reference_gps_week: a full GPS week close (within 512 weeks) to the almanac's, used
            to resolve its 10-bit week into ``full_week``; None leaves ``full_week`` = -1.

    Returns:
        ``AlmanacRecords`` sorted by PRN, angles converted to radians (SEM semicircles times
        IS-GPS-200's pi) and the SEM inclination offset added to 0.30 semicircles.

    Raises:
        ValueError: naming the file and line, if the content is neither format or a line
            cannot be read.
    """
    path = str(path)
    with open(path, encoding="ascii", errors="replace") as stream:
        lines = stream.read().splitlines()
    records = _read_yuma(lines, path) if _is_yuma(lines) else _read_sem(lines, path)
    if not records:
        raise _error(path, len(lines), "no almanac records")
    check_orbit_records(path, [r["prn"] for r in records], [r["e"] for r in records],
                        [r["sqrt_a"] for r in records], [r["_line"] for r in records])
    names = [f.name for f in dataclasses.fields(AlmanacRecords)]
    for record in records:
        week = int(round(record["week"])) % _WEEK_ROLLOVER
        record["week"] = week
        if reference_gps_week is None:
            record["full_week"] = -1
        else:
            record["full_week"] = week + _WEEK_ROLLOVER * int(
                round((reference_gps_week - week) / _WEEK_ROLLOVER)
            )
    columns = {name: np.array([r[name] for r in records], dtype=float) for name in names}
    for name in _INTEGER_FIELDS:
        columns[name] = np.rint(columns[name]).astype(np.int64)
    order = np.argsort(columns["prn"], kind="stable")
    return AlmanacRecords(**{name: columns[name][order] for name in names})


def resolve_almanac_week(almanac, gps_week):
    """Full GPS week of each almanac record's toa, near ``gps_week`` where it is unknown.

    Args:
        almanac: ``AlmanacRecords``.
        gps_week: full GPS week(s) broadcastable with the records.

    Returns:
        int array: ``full_week`` where it is known (>= 0), otherwise the week congruent to
        ``week`` modulo 1024 nearest ``gps_week``.
    """
    gps_week = np.asarray(gps_week, dtype=np.int64)
    nearest = almanac.week + _WEEK_ROLLOVER * np.rint(
        (gps_week - almanac.week) / _WEEK_ROLLOVER
    ).astype(np.int64)
    return np.where(almanac.full_week >= 0, almanac.full_week, nearest)


def almanac_states(
    almanac, prn, gps_week, gps_seconds, include_relativity=True, require_healthy=True
):
    """GPS satellite positions, velocities and clock offsets from almanac records.

    The IS-GPS-200 orbit algorithm with the almanac parameters (no harmonic corrections,
    delta-n, IDOT or af2), the analytic velocity, and the clock af0 + af1 (t - toa).

    Args:
        almanac: ``AlmanacRecords`` (from ``read_almanac`` or ``nominal_constellation``).
        prn: PRN number(s), int or array.
        gps_week: full GPS week(s), int or array.
        gps_seconds: seconds of ``gps_week`` [s], GPS time; ``prn``, ``gps_week`` and
            ``gps_seconds`` broadcast together to n instants (a scalar request is n = 1, so
            outputs always have a leading axis of length n).
        include_relativity: add the relativistic term F e sqrt_a sin(E), as for the broadcast
            ephemeris. IS-GPS-200 20.3.3.5.2.3 writes the almanac clock as af0 + af1 tk
            alone; the default True keeps the almanac and ephemeris clocks the same quantity.
        require_healthy: raise for a PRN whose records are all unhealthy (health != 0).

    Returns:
        (p_E (n, 3) [m] in E, v_E (n, 3) [m/s] relative to E expressed in E,
        clock_offset_s (n,) [s]). For a PRN with several records, the one whose toa is
        nearest each instant (healthy ones only if ``require_healthy``).

    Raises:
        ValueError: if a PRN has no (healthy) record.
    """
    prn, gps_week, gps_seconds = np.broadcast_arrays(
        np.asarray(prn, dtype=np.int64),
        np.asarray(gps_week, dtype=np.int64),
        np.asarray(gps_seconds, dtype=float),
    )
    prn, gps_week, gps_seconds = prn.reshape(-1), gps_week.reshape(-1), gps_seconds.reshape(-1)
    selected = np.empty(prn.shape, dtype=np.int64)
    for sv in np.unique(prn):
        wanted = prn == sv
        usable = almanac.prn == sv
        if require_healthy:
            usable &= almanac.health == 0
        candidates = np.flatnonzero(usable)
        if candidates.size == 0:
            kind = "healthy " if require_healthy else ""
            raise ValueError(f"no {kind}almanac record for PRN {sv:02d}")
        record = almanac.subset(candidates)
        weeks = resolve_almanac_week(record, gps_week[wanted, None])
        age = seconds_between(
            gps_week[wanted, None], gps_seconds[wanted, None], weeks, record.toa[None, :]
        )
        selected[wanted] = candidates[np.argmin(np.abs(age), axis=1)]
    r = almanac.subset(selected)
    tk = seconds_between(gps_week, gps_seconds, resolve_almanac_week(r, gps_week), r.toa)
    return keplerian_states(
        sqrt_a=r.sqrt_a,
        e=r.e,
        m0=r.m0,
        omega=r.omega,
        i0=r.i0,
        omega0=r.omega0,
        omega_dot=r.omega_dot,
        t_ref=r.toa,
        tk=tk,
        tc=tk,
        af0=r.af0,
        af1=r.af1,
        include_relativity=include_relativity,
    )
