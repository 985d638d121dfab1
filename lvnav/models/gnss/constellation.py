"""The nominal 24-slot GPS constellation as almanac records.

Slots from the GPS SPS Performance Standard (3rd edition, October 2001), Table 3-1 "Reference
Orbit Slot Assignments as of the Defined Epoch": six planes A to F whose right ascensions of
the ascending node (RAAN) are 60 deg apart, four slots per plane with the unevenly spaced
arguments of latitude of the table, defined at the epoch 1993-07-01 00:00 UTC, when the
Greenwich hour angle was 18 h 36 min 14.4 s. The orbits are circular, inclined 55 deg, with a
semi-major axis of 26 559.7 km, and regress at the table A-2-1 nominal rate of
-4.4874e-7 deg/s. (The later editions' Table 3.2-1 lists the baseline slots of the same
constellation; the values here are those of the 2001 table.)

Placement in time: the ground track of a GPS orbit repeats every sidereal day, so the table's
Earth-relative geometry (node longitude = RAAN - Greenwich hour angle, argument of latitude)
is placed at the requested ``toa``. The result is the nominal geometry; it does not reproduce
where the real satellites were at that date.
"""

import numpy as np

from lvnav.models.gnss.almanac import AlmanacRecords
from lvnav.models.gnss.constants import OMEGA_DOT_E

NOMINAL_SLOTS = tuple(f"{plane}{k}" for plane in "ABCDEF" for k in range(1, 5))
"""Slot names in PRN order: PRN 1 is slot A1, PRN 2 is A2, ..., PRN 24 is F4."""

# Table 3-1 of the 2001 SPS PS: (RAAN [deg], argument of latitude [deg]) per slot.
_SLOT_RAAN_AND_LATITUDE_DEG = {
    "A1": (272.847, 268.126), "A2": (272.847, 161.786),
    "A3": (272.847, 11.676), "A4": (272.847, 41.806),
    "B1": (332.847, 80.956), "B2": (332.847, 173.336),
    "B3": (332.847, 309.976), "B4": (332.847, 204.376),
    "C1": (32.847, 111.876), "C2": (32.847, 11.796),
    "C3": (32.847, 339.666), "C4": (32.847, 241.556),
    "D1": (92.847, 135.226), "D2": (92.847, 265.446),
    "D3": (92.847, 35.156), "D4": (92.847, 167.356),
    "E1": (152.847, 197.046), "E2": (152.847, 302.596),
    "E3": (152.847, 66.066), "E4": (152.847, 333.686),
    "F1": (212.847, 238.886), "F2": (212.847, 345.226),
    "F3": (212.847, 105.206), "F4": (212.847, 135.346),
}  # fmt: skip

NOMINAL_SEMI_MAJOR_AXIS_M = 26559.7e3
"""[m] semi-major axis of the nominal orbits."""

NOMINAL_INCLINATION_RAD = np.deg2rad(55.0)
"""[rad] inclination of the nominal orbit planes."""

NOMINAL_RATE_OF_RIGHT_ASCENSION_RAD_S = np.deg2rad(-4.4874e-7)
"""[rad/s] nodal regression of the nominal orbits (SPS PS 2001 Table A-2-1, -4.4874e-7 deg/s)."""

GREENWICH_HOUR_ANGLE_AT_SLOT_EPOCH_RAD = np.deg2rad((18.0 + 36.0 / 60.0 + 14.4 / 3600.0) * 15.0)
"""[rad] Greenwich hour angle at the slot table's epoch, 18 h 36 min 14.4 s."""


def nominal_constellation(gps_week, toa_s):
    """Almanac records of the nominal 24-slot constellation, referenced to (gps_week, toa_s).

    Args:
        gps_week: full GPS week of the reference time (int).
        toa_s: reference time, seconds of ``gps_week`` [s].

    Returns:
        ``AlmanacRecords`` that ``almanac_states`` accepts: PRN 1 to 24 in the order of
        ``NOMINAL_SLOTS``, all healthy, e = 0, argument of perigee 0 (so the mean anomaly is
        the argument of latitude of the table), clocks zero, ``week`` = gps_week mod 1024 and
        ``full_week`` = gps_week. At t = toa each orbit's ascending node is at the Earth
        longitude RAAN - GHA of the table's epoch.
    """
    raan_deg, latitude_deg = np.array([_SLOT_RAAN_AND_LATITUDE_DEG[s] for s in NOMINAL_SLOTS]).T
    node_longitude = np.deg2rad(raan_deg) - GREENWICH_HOUR_ANGLE_AT_SLOT_EPOCH_RAD
    # IS-GPS-200: Omega(t) = Omega0 + (Omega_dot - Omega_dot_e) tk - Omega_dot_e toa.
    omega0 = np.angle(np.exp(1j * (node_longitude + OMEGA_DOT_E * toa_s)))
    m0 = np.angle(np.exp(1j * np.deg2rad(latitude_deg)))
    count = len(NOMINAL_SLOTS)

    def full(value, dtype=float):
        return np.full(count, value, dtype=dtype)

    return AlmanacRecords(
        prn=np.arange(1, count + 1, dtype=np.int64),
        health=full(0, np.int64),
        e=full(0.0),
        toa=full(float(toa_s)),
        i0=full(NOMINAL_INCLINATION_RAD),
        omega_dot=full(NOMINAL_RATE_OF_RIGHT_ASCENSION_RAD_S),
        sqrt_a=full(np.sqrt(NOMINAL_SEMI_MAJOR_AXIS_M)),
        omega0=omega0,
        omega=full(0.0),
        m0=m0,
        af0=full(0.0),
        af1=full(0.0),
        week=full(int(gps_week) % 1024, np.int64),
        full_week=full(int(gps_week), np.int64),
        svn=full(-1, np.int64),
        ura_index=full(-1, np.int64),
        config=full(-1, np.int64),
    )
