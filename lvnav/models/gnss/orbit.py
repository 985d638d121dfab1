"""The GPS user algorithm for satellite position, velocity and clock (IS-GPS-200 Table 20-IV).

One vectorized implementation serves the broadcast ephemeris (``ephemeris.py``, with the six
harmonic corrections, delta-n and IDOT) and the almanac (``almanac.py``, where those terms are
zero). Positions and velocities are in E (ECEF, WGS 84) at the instant given; velocities are
the analytic time derivatives of the same equations, relative to E (the rotation of E is in
the node rate Omega-dot - Omega-dot_e), so they are what a finite difference of the positions
gives.
"""

import numpy as np

from lvnav.models.gnss.constants import MU, OMEGA_DOT_E, F

KEPLER_TOLERANCE_RAD = 1e-12
"""[rad] Kepler's equation is iterated until the eccentric-anomaly update is below this."""

_KEPLER_MAX_ITERATIONS = 30


def solve_kepler(mean_anomaly_rad, e):
    """Eccentric anomaly E [rad] from Kepler's equation M = E - e sin E, by Newton iteration.

    Iterates until every element's update is below ``KEPLER_TOLERANCE_RAD`` (1e-12 rad);
    near-circular GPS orbits (e < 0.03) need three or four iterations.

    Args:
        mean_anomaly_rad: M [rad], scalar or array.
        e: eccentricity [-], broadcastable with M, 0 <= e < 1.

    Returns:
        E [rad], array of the broadcast shape, in the same revolution as M.

    Raises:
        RuntimeError: if the iteration does not converge (it always does for e < 0.9).
    """
    E, converged = _newton_kepler(mean_anomaly_rad, e)
    if not np.all(converged):
        raise RuntimeError("Kepler's equation did not converge")
    return E


def _newton_kepler(mean_anomaly_rad, e):
    """(E, converged): :func:`solve_kepler`'s iteration, and where it converged."""
    M = np.asarray(mean_anomaly_rad, dtype=float)
    e = np.asarray(e, dtype=float)
    E = M + e * np.sin(M)
    converged = np.zeros(np.broadcast(M, e).shape, dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(_KEPLER_MAX_ITERATIONS):
            dE = (E - e * np.sin(E) - M) / (1.0 - e * np.cos(E))
            E = E - dE
            converged = np.abs(dE) < KEPLER_TOLERANCE_RAD
            if np.all(converged):
                break
    return E, converged


_REVOLUTION_RAD = np.linspace(0.0, 2.0 * np.pi, 73)
"""Mean anomalies every 5 degrees over one revolution: where a record's Kepler's equation is
tried when the record is read."""


def check_orbit_records(path, prn, e, sqrt_a, lines) -> None:
    """Raise ``ValueError`` naming the file, the PRN and the record's line for the first record
    (of a navigation file or an almanac) whose orbit the user algorithm cannot evaluate: an
    eccentricity outside [0, 1), a semi-major axis that is not positive, or one whose Kepler's
    equation does not converge at some mean anomaly of the revolution.

    Args:
        path: the file, for the message.
        prn, e, sqrt_a, lines: per record: PRN, eccentricity, sqrt(a) [m^(1/2)], the line of
            the file on which the record starts.
    """
    e = np.asarray(e, dtype=float)
    sqrt_a = np.asarray(sqrt_a, dtype=float)
    bad_e = ~((e >= 0.0) & (e < 1.0))
    bad_a = ~(sqrt_a > 0.0)
    _, converged = _newton_kepler(_REVOLUTION_RAD[None, :], e[:, None])
    no_solution = ~np.all(converged, axis=1)
    for k in np.flatnonzero(bad_e | bad_a | no_solution):
        what = (f"eccentricity {float(e[k])!r} outside [0, 1)" if bad_e[k] else
                f"sqrt(a) {float(sqrt_a[k])!r} is not positive" if bad_a[k] else
                f"Kepler's equation does not converge for eccentricity {float(e[k])!r}")
        raise ValueError(f"{path}, line {lines[k]}: PRN {int(prn[k]):02d}, the record of this "
                         f"line: {what}")


def keplerian_states(
    *,
    sqrt_a,
    e,
    m0,
    omega,
    i0,
    omega0,
    omega_dot,
    t_ref,
    tk,
    tc,
    af0,
    af1,
    af2=0.0,
    delta_n=0.0,
    idot=0.0,
    cuc=0.0,
    cus=0.0,
    crc=0.0,
    crs=0.0,
    cic=0.0,
    cis=0.0,
    include_relativity=True,
):
    """Satellite position, velocity (E) and clock offset by the IS-GPS-200 user algorithm.

    All arguments broadcast against each other (one element per evaluation). Angles in
    radians, angular rates in rad/s, the harmonic amplitudes ``c*c``/``c*s`` in rad (u, i) or
    m (r), as they appear in RINEX navigation files.

    Args:
        sqrt_a: square root of the semi-major axis [m^(1/2)].
        e: eccentricity [-].
        m0: mean anomaly at the reference time [rad].
        omega: argument of perigee [rad].
        i0: inclination at the reference time [rad].
        omega0: longitude of the ascending node of the orbit plane at the weekly epoch [rad]
            (IS-GPS-200's Omega_0).
        omega_dot: rate of right ascension [rad/s].
        t_ref: reference time of the orbit, seconds of its GPS week [s] (toe or toa); enters
            the node longitude as -Omega-dot_e t_ref.
        tk: time from the reference epoch, t - t_ref with full weeks [s].
        tc: time from the clock reference epoch, t - toc with full weeks [s].
        af0, af1, af2: clock polynomial [s], [s/s], [s/s^2].
        delta_n: mean motion difference [rad/s].
        idot: rate of inclination [rad/s].
        cuc, cus, crc, crs, cic, cis: harmonic correction amplitudes.
        include_relativity: add the relativistic clock term F e sqrt_a sin(E).

    Returns:
        (p_E, v_E, clock_offset_s): positions [m] with shape (..., 3), velocities [m/s] with
        shape (..., 3), clock offsets [s] with the broadcast shape.
    """
    A = np.asarray(sqrt_a, dtype=float) ** 2
    n = np.sqrt(MU / A**3) + delta_n
    M = m0 + n * tk
    E = solve_kepler(M, e)
    sin_E = np.sin(E)
    cos_E = np.cos(E)
    one_minus_e_cos_E = 1.0 - e * cos_E
    sqrt_1_e2 = np.sqrt(1.0 - e * e)
    nu = np.arctan2(sqrt_1_e2 * sin_E, cos_E - e)
    phi = nu + omega
    sin_2phi = np.sin(2.0 * phi)
    cos_2phi = np.cos(2.0 * phi)
    u = phi + cus * sin_2phi + cuc * cos_2phi
    r = A * one_minus_e_cos_E + crs * sin_2phi + crc * cos_2phi
    i = i0 + cis * sin_2phi + cic * cos_2phi + idot * tk
    node_rate = omega_dot - OMEGA_DOT_E
    Omega = omega0 + node_rate * tk - OMEGA_DOT_E * t_ref

    # Derivatives with respect to t of the same quantities.
    E_dot = n / one_minus_e_cos_E
    nu_dot = E_dot * sqrt_1_e2 / one_minus_e_cos_E
    u_dot = nu_dot * (1.0 + 2.0 * (cus * cos_2phi - cuc * sin_2phi))
    r_dot = A * e * sin_E * E_dot + 2.0 * nu_dot * (crs * cos_2phi - crc * sin_2phi)
    i_dot = idot + 2.0 * nu_dot * (cis * cos_2phi - cic * sin_2phi)

    cos_u = np.cos(u)
    sin_u = np.sin(u)
    x_orb = r * cos_u
    y_orb = r * sin_u
    x_orb_dot = r_dot * cos_u - r * u_dot * sin_u
    y_orb_dot = r_dot * sin_u + r * u_dot * cos_u

    cos_O = np.cos(Omega)
    sin_O = np.sin(Omega)
    cos_i = np.cos(i)
    sin_i = np.sin(i)
    x = x_orb * cos_O - y_orb * cos_i * sin_O
    y = x_orb * sin_O + y_orb * cos_i * cos_O
    z = y_orb * sin_i
    x_dot = (
        x_orb_dot * cos_O
        - y_orb_dot * cos_i * sin_O
        + y_orb * sin_i * sin_O * i_dot
        - (x_orb * sin_O + y_orb * cos_i * cos_O) * node_rate
    )
    y_dot = (
        x_orb_dot * sin_O
        + y_orb_dot * cos_i * cos_O
        - y_orb * sin_i * cos_O * i_dot
        + (x_orb * cos_O - y_orb * cos_i * sin_O) * node_rate
    )
    z_dot = y_orb_dot * sin_i + y_orb * cos_i * i_dot

    clock = af0 + af1 * tc + af2 * tc * tc
    if include_relativity:
        clock = clock + F * e * np.sqrt(A) * sin_E
    p_E = np.stack(np.broadcast_arrays(x, y, z), axis=-1)
    v_E = np.stack(np.broadcast_arrays(x_dot, y_dot, z_dot), axis=-1)
    return p_E, v_E, np.asarray(clock, dtype=float) + np.zeros(np.shape(x))
