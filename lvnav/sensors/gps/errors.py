"""Per-run errors of the broadcast ephemerides and satellite clocks (signal-in-space errors).

The navigation message describes each satellite's orbit and clock only approximately: the
true satellite is displaced from its broadcast position by a few decimetres radially and a
metre or two along and across its track, and its clock differs from the broadcast polynomial
by a few nanoseconds (seed paper, Introduction, problem 5: "a method of calculating
ephemeris of navigation satellites in consideration of possible errors, clock drifts on
board the navigation satellites").

Model: for each satellite one draw per run, held for the whole flight (the errors of a
broadcast ephemeris vary over hours, a launch lasts under one): a displacement constant in
the satellite's radial / along-track / cross-track (RTN) frame, a clock offset and a clock
drift offset, zero-mean Gaussian with the sigmas of ``EphemerisErrorSigmas``. The velocity is
left unchanged: the rotation of the RTN frame moves a 1.5 m offset by 2e-4 m/s.

The default sigmas are representative of the GPS broadcast navigation message around 2010
(the IGS product table gives about 1 m for broadcast orbits and 2.5 ns standard deviation
for broadcast clocks, and the along-track error dominates the orbit's): radial 0.5 m, along
1.5 m, cross 1.0 m, clock 2.5 ns (0.75 m); the signal-in-space range error is then close to
1 m RMS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lvnav.models.gnss.constants import OMEGA_DOT_E, C


@dataclass(frozen=True)
class EphemerisErrorSigmas:
    """One-sigma per-run errors of the broadcast ephemeris and clock of each satellite.

    Attributes:
        radial_m, along_track_m, cross_track_m: orbit errors in the satellite's RTN frame, m.
        clock_s: clock offset error, s.
        clock_drift: clock rate error, s/s.
    """

    radial_m: float = 0.5
    along_track_m: float = 1.5
    cross_track_m: float = 1.0
    clock_s: float = 2.5e-9
    clock_drift: float = 0.0

    def range_error_sigma_m(self) -> float:
        """The 1-sigma of the signal-in-space range error (SISRE) these sigmas give a user on
        the ground, m: sqrt((w_R sigma_R)^2 + (c sigma_clock)^2 + w_AC^2 (sigma_A^2 +
        sigma_C^2)), with GPS's global-average weights w_R = 0.98 and w_AC^2 = 1/49
        (Montenbruck, Steigenberger and Hauschild, "Broadcast versus precise ephemerides: a
        multi-GNSS perspective", GPS Solutions 19, 2015) and the radial and clock errors
        independent. The defaults give 0.93 m. Above the ground the lines of sight leave the
        satellite a little further from its nadir (15.5 deg at 700 km instead of 13.9 deg):
        the weights change by under 1 %."""
        return float(np.sqrt((0.98 * self.radial_m) ** 2 + (C * self.clock_s) ** 2
                             + (self.along_track_m**2 + self.cross_track_m**2) / 49.0))

    @classmethod
    def none(cls) -> EphemerisErrorSigmas:
        """No error: the true satellites are the broadcast ones."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class SatelliteErrors:
    """This run's errors, one row per satellite.

    Attributes:
        prn: (n,) PRNs.
        rtn_m: (n, 3) true minus broadcast position in (radial, along-track, cross-track), m.
        clock_s: (n,) true minus broadcast clock offset, s.
        clock_drift: (n,) true minus broadcast clock rate, s/s (the offset grows by
            ``clock_drift (t - t0)`` from lift-off).
    """

    prn: np.ndarray
    rtn_m: np.ndarray
    clock_s: np.ndarray
    clock_drift: np.ndarray

    def __len__(self):
        return int(self.prn.size)


def draw_satellite_errors(prn, sigmas: EphemerisErrorSigmas,
                          rng: np.random.Generator) -> SatelliteErrors:
    """Draw each satellite's errors (five standard normals per satellite, in PRN order)."""
    prn = np.asarray(prn, dtype=np.int64).reshape(-1)
    z = rng.standard_normal((prn.size, 5))
    scale = np.array([sigmas.radial_m, sigmas.along_track_m, sigmas.cross_track_m,
                      sigmas.clock_s, sigmas.clock_drift])
    e = z * scale
    return SatelliteErrors(prn, e[:, 0:3].copy(), e[:, 3].copy(), e[:, 4].copy())


def no_satellite_errors(prn) -> SatelliteErrors:
    """Zero errors for the given PRNs."""
    prn = np.asarray(prn, dtype=np.int64).reshape(-1)
    return SatelliteErrors(prn, np.zeros((prn.size, 3)), np.zeros(prn.size), np.zeros(prn.size))


def rtn_axes_E(p_E, v_E):
    """The RTN axes of each satellite, as the columns of (n, 3, 3) matrices in E.

    Radial R = p / |p|; cross-track N along the orbit's angular momentum p x v_I, with
    v_I = v_E + omega_e x p the inertial velocity (expressed in E); along-track T = N x R.

    Args:
        p_E: (n, 3) positions in E, m.
        v_E: (n, 3) velocities relative to E, m/s.
    """
    p = np.atleast_2d(np.asarray(p_E, dtype=float))
    v = np.atleast_2d(np.asarray(v_E, dtype=float)).copy()
    v[:, 0] -= OMEGA_DOT_E * p[:, 1]
    v[:, 1] += OMEGA_DOT_E * p[:, 0]
    r = p / np.linalg.norm(p, axis=1, keepdims=True)
    h = _cross(p, v)
    n = h / np.linalg.norm(h, axis=1, keepdims=True)
    return np.stack([r, _cross(n, r), n], axis=-1)


def _cross(a, b):
    """Row-wise a x b of (n, 3) arrays (np.cross costs several times more on small arrays)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                     a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def apply_orbit_errors(p_E, v_E, rtn_m):
    """True positions (n, 3) in E, m: the broadcast ones displaced by ``rtn_m`` in RTN."""
    axes = rtn_axes_E(p_E, v_E)
    return np.asarray(p_E, dtype=float) + np.einsum("nij,nj->ni", axes,
                                                    np.atleast_2d(rtn_m))
