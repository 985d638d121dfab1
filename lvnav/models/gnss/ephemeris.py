"""GPS satellite position, velocity and clock from broadcast ephemerides (IS-GPS-200 20.3.3.4.3).

The records come from ``read_navigation_file``. For each requested instant the record used is
the healthy one (``health == 0``) of that PRN whose toe is nearest the instant, the distance
being taken with full weeks (so records of the previous or next week are found across a week
crossover). The algorithm is that of IS-GPS-200 Table 20-IV, the velocity the analytic time
derivative of its equations (``orbit.keplerian_states``); the clock's rate is
``satellite_clock_drift``.
"""

import numpy as np

from lvnav.models.gnss.constants import MU, F
from lvnav.models.gnss.gps_time import seconds_between
from lvnav.models.gnss.orbit import keplerian_states, solve_kepler
from lvnav.models.gnss.rinex import EphemerisRecords, NavigationData


def _records(ephemerides):
    if isinstance(ephemerides, NavigationData):
        return ephemerides.ephemerides
    if isinstance(ephemerides, EphemerisRecords):
        return ephemerides
    raise TypeError("ephemerides must be NavigationData or EphemerisRecords")


def _broadcast_request(prn, gps_week, gps_seconds):
    prn, gps_week, gps_seconds = np.broadcast_arrays(
        np.asarray(prn, dtype=np.int64),
        np.asarray(gps_week, dtype=np.int64),
        np.asarray(gps_seconds, dtype=float),
    )
    return prn.reshape(-1), gps_week.reshape(-1), gps_seconds.reshape(-1)


def select_ephemeris(ephemerides, prn, gps_week, gps_seconds, max_age_s=None):
    """Indices of the records that ``satellite_states`` uses.

    Args:
        ephemerides: ``NavigationData`` or its ``EphemerisRecords``.
        prn: PRN number(s), int or array.
        gps_week: full GPS week(s) of the instants, int or array.
        gps_seconds: seconds of ``gps_week`` [s] (GPS time), float or array. ``prn``,
            ``gps_week`` and ``gps_seconds`` broadcast together; a scalar request is n = 1.
        max_age_s: if given [s], refuse an instant farther than this from the toe of the
            record chosen (the broadcast orbit degrades to kilometres some hours from toe; the
            curve fit interval is 4 h). None (default): no limit.

    Returns:
        int array of shape (n,): for each instant, the index into the records of the healthy
        (``health == 0``) record of that PRN whose toe is nearest the instant (with full
        weeks); on a tie, the earlier toe.

    Raises:
        ValueError: if a requested PRN has no healthy record, or none within ``max_age_s``.
    """
    records = _records(ephemerides)
    prn, gps_week, gps_seconds = _broadcast_request(prn, gps_week, gps_seconds)
    selected = np.empty(prn.shape, dtype=np.int64)
    for sv in np.unique(prn):
        wanted = prn == sv
        of_sv = records.prn == sv
        candidates = np.flatnonzero(of_sv & (records.health == 0))
        if candidates.size == 0:
            kind = "healthy " if np.any(of_sv) else ""
            raise ValueError(f"no {kind}ephemeris record for PRN {sv:02d}")
        age = seconds_between(
            gps_week[wanted, None],
            gps_seconds[wanted, None],
            records.week[candidates][None, :],
            records.toe[candidates][None, :],
        )
        nearest = np.argmin(np.abs(age), axis=1)
        selected[wanted] = candidates[nearest]
        worst = np.max(np.abs(age[np.arange(nearest.size), nearest]))
        if max_age_s is not None and worst > max_age_s:
            raise ValueError(
                f"PRN {sv:02d}: the nearest healthy ephemeris record is {worst:.0f} s from the"
                f" toe (max_age_s = {max_age_s:.0f} s)"
            )
    return selected


def satellite_states(ephemerides, prn, gps_week, gps_seconds, include_tgd=False, max_age_s=None):
    """GPS satellite positions, velocities and clock offsets from broadcast ephemerides.

    Implements the IS-GPS-200 user algorithm (Table 20-IV): mean motion corrected by
    delta-n, Kepler's equation iterated to 1e-12 rad, the second-harmonic corrections to the
    argument of latitude, radius and inclination, and the rotation to ECEF; the velocity is
    the analytic derivative of the same equations. For each instant, the healthy record of
    the PRN nearest its toe is used (``select_ephemeris``).

    Args:
        ephemerides: ``NavigationData`` or its ``EphemerisRecords``.
        prn: PRN number(s), int or array.
        gps_week: full GPS week(s), int or array.
        gps_seconds: seconds of ``gps_week`` [s], GPS time of signal transmission; float or
            array. ``prn``, ``gps_week`` and ``gps_seconds`` broadcast together to n
            instants (flattened); a scalar request gives n = 1, so outputs always have a
            leading axis of length n.
        include_tgd: subtract T_GD from the clock offset. False by default: the broadcast
            clock (af0, af1, af2) refers to the L1/L2 P(Y) ionosphere-free combination, as
            the precise clock products do. An L1 C/A (single-frequency) user sets it True
            (IS-GPS-200 20.3.3.3.3.2: (dt_sv)_L1 = dt_sv - T_GD).
        max_age_s: as in ``select_ephemeris`` (None: no limit).

    Returns:
        (p_E, v_E, clock_offset_s):
            p_E: (n, 3) [m], antenna phase centre in E (ECEF, WGS 84) at the given instant.
            v_E: (n, 3) [m/s], its velocity relative to E, expressed in E.
            clock_offset_s: (n,) [s], satellite clock offset dt_sv = af0 + af1 (t - toc)
                + af2 (t - toc)^2 + F e sqrt_a sin(E_k) (relativistic term included), minus
                T_GD if ``include_tgd``. GPS time = satellite time - dt_sv.

    Raises:
        ValueError: if a requested PRN has no healthy record, or none within ``max_age_s``.
    """
    records = _records(ephemerides)
    prn, gps_week, gps_seconds = _broadcast_request(prn, gps_week, gps_seconds)
    index = select_ephemeris(records, prn, gps_week, gps_seconds, max_age_s)
    r = records.subset(index)
    p_E, v_E, clock = keplerian_states(
        sqrt_a=r.sqrt_a,
        e=r.e,
        m0=r.m0,
        omega=r.omega,
        i0=r.i0,
        omega0=r.omega0,
        omega_dot=r.omega_dot,
        t_ref=r.toe,
        tk=seconds_between(gps_week, gps_seconds, r.week, r.toe),
        tc=seconds_between(gps_week, gps_seconds, r.toc_week, r.toc),
        af0=r.af0,
        af1=r.af1,
        af2=r.af2,
        delta_n=r.delta_n,
        idot=r.idot,
        cuc=r.cuc,
        cus=r.cus,
        crc=r.crc,
        crs=r.crs,
        cic=r.cic,
        cis=r.cis,
    )
    if include_tgd:
        clock = clock - r.tgd
    return p_E, v_E, clock


def satellite_clock_drift(*, sqrt_a, e, m0, delta_n, tk, tc, af1, af2,
                          include_relativity=True):
    """Rate of the IS-GPS-200 satellite clock offset, s/s, from the ephemeris records.

    d/dt [af0 + af1 tc + af2 tc^2 + F e sqrt(A) sin E] = af1 + 2 af2 tc
    + F e sqrt(A) cos E dE/dt, dE/dt = n / (1 - e cos E), n = sqrt(mu / A^3) + delta_n
    (``satellite_states`` gives the offset, not its rate). The
    relativistic part is at most 1e-13 s/s.

    Args (broadcast together): the records' sqrt_a [m^1/2], e, m0 [rad], delta_n [rad/s], af1
    [s/s], af2 [s/s^2]; tk, tc: time from toe and from toc [s].
    """
    A = np.asarray(sqrt_a, dtype=float) ** 2
    n = np.sqrt(MU / A**3) + delta_n
    drift = af1 + 2.0 * af2 * np.asarray(tc, dtype=float)
    if include_relativity:
        E = solve_kepler(m0 + n * tk, e)
        cos_E = np.cos(E)
        drift = drift + F * e * np.sqrt(A) * cos_E * n / (1.0 - e * cos_E)
    return np.asarray(drift, dtype=float)
