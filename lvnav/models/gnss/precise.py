"""Precise GPS satellite states from IGS products: an SP3 orbit and a RINEX clock file.

:class:`PreciseEphemeris` gives each satellite's centre-of-mass position and velocity in E and
its clock offset and rate at any GPS time inside the products, plain numpy (no Drake).

Orbit: Lagrange interpolation of the SP3 positions (E, ECEF) over ``n_nodes`` consecutive
epochs centred on the instant (default 10: the instant lies between the 5th and 6th node; 9
or 11: the middle node is the epoch nearest the instant). The velocity is the analytic time
derivative of the same interpolating polynomial (relative to E, since the nodes are ECEF). The
IGS practice (e.g. Schenewerk, "A brief review of basic GPS orbit interpolation strategies",
GPS Solutions 6, 2003) gives millimetre-level errors for 10 nodes at 15 min; on CODE's 5 min
orbit of 2021-04-28 a node held out and interpolated from the 10 around it (a 10 min gap in the
middle) is within 4.4 mm (RMS 2.2 mm), tests/unit/test_gps_precise.py.

Clock: linear interpolation between consecutive records of the RINEX clock file (or of the
SP3's own clocks when no clock file is given), the rate the slope of the segment. Satellite
clocks carry white and random-walk frequency noise, which a high-order polynomial would
amplify: linear interpolation is the usual practice for 30 s clocks. Measured on CODE's final
clocks of 2021-04-28 (tests/unit/test_gps_precise.py): a 30 s record interpolated from its
neighbours 60 s apart (twice the real spacing) is within 0.23 ns (7 cm) of the file, RMS
0.04 ns (1.2 cm); linear interpolation of 5 min records (SP3 clocks, igs15904.clk) against the
30 s records in between: within 0.47 ns (14 cm), RMS 0.08 ns (2.5 cm).

Coverage: an instant is covered when its whole node window lies inside the SP3 file (the
first ``n_nodes // 2 - 1`` and the last ``n_nodes // 2`` intervals are not covered for
n_nodes = 10: 20 and 25 min at 5 min) and it lies between two clock records. Outside the
products, or where a satellite lacks a node or a record, :meth:`PreciseEphemeris.states`
raises (never an extrapolation); :meth:`PreciseEphemeris.check_span` checks a flight's span
once, at build time.

Conventions the user must apply (this model does not):
- the SP3 and RINEX clock biases *exclude* the periodic relativistic correction: the clock of
  the signal is ``clock_s + relativistic_clock_correction_s(p, v)`` (IS-GPS-200 20.3.3.3.3.1,
  dt_rel = -2 r.v / c^2, which the broadcast clock's F e sqrt(A) sin E approximates);
- they refer to the ionosphere-free P(Y) code combination: an L1 C/A user subtracts T_GD
  (IS-GPS-200 20.3.3.3.3.2), taken from the broadcast record in force;
- SP3 positions are those of the satellite's centre of mass, the broadcast ephemeris gives
  the antenna phase centre. Without an ANTEX file (not read here) the phase-centre offset
  (0.5-2.6 m depending on the satellite block, mostly along the nadir direction) remains in
  any broadcast-minus-precise difference.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from lvnav.models.gnss.clock import PreciseClock, read_rinex_clock
from lvnav.models.gnss.constants import MU, OMEGA_DOT_E, C
from lvnav.models.gnss.gps_time import seconds_between
from lvnav.models.gnss.sp3 import PreciseOrbit, read_sp3

NODE_COUNTS = (9, 10, 11)
"""Allowed numbers of Lagrange nodes."""


def relativistic_clock_correction_s(p_E, v_E):
    """The periodic relativistic clock correction dt_rel = -2 r.v_I / c^2, s (IS-GPS-200
    20.3.3.3.3.1, the user adds it to a precise clock).

    r.v_I is the same in E as in I: v_I = v_E + omega_e x r, and omega_e x r is orthogonal
    to r, so the ECEF position and velocity give it directly.

    Args:
        p_E: (..., 3) positions in E, m.
        v_E: (..., 3) velocities relative to E, m/s.
    """
    p = np.asarray(p_E, dtype=float)
    v = np.asarray(v_E, dtype=float)
    return -2.0 * np.einsum("...i,...i->...", p, v) / C**2


def relativistic_clock_rate(p_E, v_E):
    """Rate of ``relativistic_clock_correction_s``, s/s: -2 (|v_I|^2 + r.a_I) / c^2 with the
    two-body acceleration a_I = -mu r / |r|^3 (J2 adds under 5e-14 s/s, 15 um/s of range
    rate) and v_I = v_E + omega_e x r."""
    p = np.asarray(p_E, dtype=float)
    v = np.array(v_E, dtype=float)
    v[..., 0] -= OMEGA_DOT_E * p[..., 1]
    v[..., 1] += OMEGA_DOT_E * p[..., 0]
    r = np.sqrt(np.einsum("...i,...i->...", p, p))
    return -2.0 * (np.einsum("...i,...i->...", v, v) - MU / r) / C**2


class PreciseEphemeris:
    """GPS satellite orbits and clocks interpolated from an SP3 file and a RINEX clock file.

    Satellites (:attr:`prn`): those with positions in the SP3 file and clock values in the
    clock source (the clock file, else the SP3's clocks); others are absent from the products.

    Time: instants are (full GPS week, seconds of week), GPS time; arrays broadcast.
    """

    def __init__(self, orbit: PreciseOrbit, clocks: PreciseClock | None = None,
                 n_nodes: int = 10):
        """
        Args:
            orbit: an SP3 file's contents (:func:`lvnav.models.gnss.sp3.read_sp3`).
            clocks: a RINEX clock file's (:func:`lvnav.models.gnss.clock.read_rinex_clock`);
                None: the SP3's own clocks.
            n_nodes: Lagrange nodes, 9, 10 or 11.

        Raises:
            ValueError: if n_nodes is not allowed or the SP3 file has fewer epochs.
        """
        if n_nodes not in NODE_COUNTS:
            raise ValueError(f"n_nodes must be one of {NODE_COUNTS}, not {n_nodes}")
        if orbit.gps_seconds.size < n_nodes:
            raise ValueError(f"{orbit.path}: {orbit.gps_seconds.size} epochs, fewer than the "
                             f"{n_nodes} interpolation nodes")
        self.orbit = orbit
        self.clocks = clocks
        self.n_nodes = int(n_nodes)
        self._week_ref = int(orbit.gps_week[0])
        self._seconds_ref = float(orbit.gps_seconds[0])
        self._t_nodes = self._since_ref(orbit.gps_week, orbit.gps_seconds)
        if clocks is None:
            clock_prn, clock_t, clock_values = orbit.prn, self._t_nodes, orbit.clock_s
        else:
            clock_prn = clocks.prn
            clock_t = self._since_ref(clocks.gps_week, clocks.gps_seconds)
            clock_values = clocks.clock_s
        has_orbit = np.any(np.isfinite(orbit.p_E[:, :, 0]), axis=0)
        has_clock = np.any(np.isfinite(clock_values), axis=0)
        prn = sorted(set(orbit.prn[has_orbit].tolist()) & set(clock_prn[has_clock].tolist()))
        if not prn:
            raise ValueError(f"{self.files}: no GPS satellite has both an orbit and a clock")
        self._prn = np.array(prn, dtype=np.int64)
        orbit_col = np.searchsorted(orbit.prn, self._prn)
        clock_col = np.searchsorted(clock_prn, self._prn)
        self._p = np.ascontiguousarray(orbit.p_E[:, orbit_col, :])  # (epochs, n, 3)
        self._clock_t = np.asarray(clock_t, dtype=float)
        self._clock = np.ascontiguousarray(clock_values[:, clock_col])  # (records, n)
        self._h = float(np.median(np.diff(self._t_nodes)))
        n = self.n_nodes
        self._offsets = np.arange(n)
        # mask[j, m, l]: l is neither j nor m (the product of the derivative's term j, m)
        j, m, ell = np.meshgrid(self._offsets, self._offsets, self._offsets, indexing="ij")
        self._keep_l = (ell != j) & (ell != m)
        self._off_diagonal = ~np.eye(n, dtype=bool)
        # w_j = prod_{m != j} (t_j - t_m) / h^(n-1) of every window (start, j)
        windows = (np.arange(self._t_nodes.size - n + 1)[:, None] + self._offsets)
        tn = self._t_nodes[windows] / self._h
        diff = tn[:, :, None] - tn[:, None, :]
        self._weights = np.prod(np.where(self._off_diagonal, diff, 1.0), axis=2)
        lo, hi = self._window_limits()
        self._t_first = float(self._t_nodes[lo])
        self._t_last = float(self._t_nodes[hi])

    @classmethod
    def from_files(cls, orbit_file, clock_file="", n_nodes: int = 10) -> PreciseEphemeris:
        """Read an SP3 file and, unless ``clock_file`` is "", a RINEX clock file."""
        orbit = read_sp3(orbit_file)
        clocks = read_rinex_clock(clock_file) if clock_file else None
        return cls(orbit, clocks, n_nodes)

    @property
    def prn(self) -> np.ndarray:
        """PRNs of the satellites in the products, (n,), increasing."""
        return self._prn.copy()

    @property
    def files(self) -> str:
        """The products' file names, for messages."""
        clock = self.clocks.path if self.clocks is not None else "(SP3 clocks)"
        return f"{self.orbit.path} + {clock}"

    def _since_ref(self, week, seconds):
        return np.asarray(seconds_between(week, seconds, self._week_ref, self._seconds_ref),
                          dtype=float)

    def _window_limits(self):
        """(first, last) node index of the covered span of the orbit."""
        n, count = self.n_nodes, self._t_nodes.size
        if n % 2 == 0:
            return n // 2 - 1, count - n // 2
        return n // 2, count - 1 - n // 2

    def _window_start(self, t):
        n, count = self.n_nodes, self._t_nodes.size
        if n % 2 == 0:
            k = np.searchsorted(self._t_nodes, t, side="right") - 1
            start = k - n // 2 + 1
        else:
            k = np.searchsorted(self._t_nodes, t)  # nearest of k - 1 and k
            k = np.clip(k, 1, count - 1)
            nearer = np.where(t - self._t_nodes[k - 1] <= self._t_nodes[k] - t, k - 1, k)
            start = nearer - n // 2
        return np.clip(start, 0, count - n)

    def _clock_segment(self, t):
        j = np.searchsorted(self._clock_t, t, side="right") - 1
        return np.clip(j, 0, self._clock_t.size - 2)

    def coverage(self):
        """(start, end) of the covered span, s from the SP3 file's first epoch (week
        ``orbit.gps_week[0]``, ``orbit.gps_seconds[0]``): orbit windows and clock records."""
        return (max(self._t_first, float(self._clock_t[0])),
                min(self._t_last, float(self._clock_t[-1])))

    def _span_text(self, t0, t1):
        return (f"week {self._week_ref}, {self._seconds_ref + t0:.1f} s to "
                f"{self._seconds_ref + t1:.1f} s of week (GPS time)")

    def check_span(self, gps_week, gps_seconds, start_s, end_s):
        """Check that the products cover every satellite from start_s to end_s after
        (gps_week, gps_seconds), at every node and clock record the interpolation needs.

        Raises:
            ValueError: naming the files, the span asked for, the span covered and, for a
                gap, the satellite.
        """
        t0 = float(self._since_ref(gps_week, gps_seconds)) + float(start_s)
        t1 = float(self._since_ref(gps_week, gps_seconds)) + float(end_s)
        c0, c1 = self.coverage()
        if t0 < c0 or t1 > c1:
            raise ValueError(f"{self.files}: the products do not cover the span "
                             f"{self._span_text(t0, t1)}; they cover {self._span_text(c0, c1)}"
                             f" ({self.n_nodes}-node orbit windows and clock records)")
        k0, k1 = self._window_start(np.array([t0, t1]))
        nodes = self._p[k0:k1 + self.n_nodes, :, 0]
        j0, j1 = self._clock_segment(np.array([t0, t1]))
        records = self._clock[j0:j1 + 2]
        for i, prn in enumerate(self._prn):
            if not np.all(np.isfinite(nodes[:, i])) or not np.all(np.isfinite(records[:, i])):
                raise ValueError(f"{self.files}: PRN {prn} lacks orbit nodes or clock records "
                                 f"in the span {self._span_text(t0, t1)}")

    def states(self, index, gps_week, gps_seconds):
        """Satellites ``index`` (positions in :attr:`prn`) at (gps_week, gps_seconds).

        Args:
            index: (k,) int.
            gps_week, gps_seconds: broadcast with index: the instant of each.

        Returns:
            (p_E (k, 3) m, v_E (k, 3) m/s relative to E, clock_s (k,) s, clock_drift (k,)
            s/s): centre-of-mass positions and velocities; the products' clock, without the
            relativistic correction and T_GD (module docstring).

        Raises:
            ValueError: naming the files and the instant, if one is not covered.
        """
        index, t = self._instants(index, gps_week, gps_seconds, self.coverage())
        p, v = self._lagrange(index, t)
        j = self._clock_segment(t)
        t_a, t_b = self._clock_t[j], self._clock_t[j + 1]
        c_a, c_b = self._clock[j, index], self._clock[j + 1, index]
        rate = (c_b - c_a) / (t_b - t_a)
        clock = c_a + rate * (t - t_a)
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(clock))):
            bad = int(np.flatnonzero(~(np.isfinite(p[:, 0]) & np.isfinite(clock)))[0])
            raise ValueError(f"{self.files}: PRN {self._prn[index[bad]]} has no orbit node or "
                             f"clock record at {self._span_text(t[bad], t[bad])}")
        return p, v, clock, rate

    def orbit_states(self, index, gps_week, gps_seconds):
        """The orbit alone (no clock): (p_E (k, 3) m, v_E (k, 3) m/s) of satellites
        ``index`` at (gps_week, gps_seconds), anywhere inside the SP3 file's node windows
        (NaN where a node is missing)."""
        index, t = self._instants(index, gps_week, gps_seconds, (self._t_first, self._t_last))
        return self._lagrange(index, t)

    def _instants(self, index, gps_week, gps_seconds, span):
        index = np.asarray(index, dtype=np.int64).reshape(-1)
        t = np.broadcast_to(self._since_ref(gps_week, gps_seconds), index.shape).astype(float)
        c0, c1 = span
        outside = (t < c0) | (t > c1)
        if np.any(outside):
            bad = float(t[np.argmax(outside)])
            raise ValueError(f"{self.files}: the instant {self._span_text(bad, bad)} is not "
                             f"covered ({self._span_text(c0, c1)})")
        return index, t

    def _lagrange(self, index, t):
        """Lagrange interpolation and its derivative, (k, 3) each.

        L_j(t) = prod_{m != j} (t - t_m) / w_j, w_j = prod_{m != j} (t_j - t_m) (per window,
        computed once); L_j'(t) = L_j(t) sum_{m != j} 1 / (t - t_m). At an instant equal to a
        node, the product forms without division: L_j = prod_{m != j} (t - t_m) / w_j and
        L_j' = sum_{m != j} prod_{l != j, m} (t - t_l) / w_j. Times are scaled by the node
        spacing."""
        h = self._h
        start = self._window_start(t)
        rows = start[:, None] + self._offsets  # (k, n)
        d = (t[:, None] - self._t_nodes[rows]) / h  # (k, n)
        w = self._weights[start]  # (k, n)
        if np.all(d != 0.0):
            inverse = 1.0 / d
            L = np.prod(d, axis=1, keepdims=True) * inverse / w
            # the sum over m != j taken directly: total - 1/d_j would cancel near a node
            others = np.where(self._off_diagonal, inverse[:, None, :], 0.0)
            dL = L * np.sum(others, axis=2) / h
        else:
            off = self._off_diagonal
            D = np.broadcast_to(d[:, None, :], (d.shape[0], *off.shape))
            L = np.prod(np.where(off, D, 1.0), axis=2) / w  # (k, n)
            DD = np.broadcast_to(d[:, None, None, :], (d.shape[0], *self._keep_l.shape))
            terms = np.prod(np.where(self._keep_l, DD, 1.0), axis=3)  # (k, j, m)
            dL = np.sum(np.where(off, terms, 0.0), axis=2) / w / h
        nodes = self._p[rows, index[:, None], :]  # (k, n, 3)
        p = (L[:, None, :] @ nodes)[:, 0, :]
        v = (dL[:, None, :] @ nodes)[:, 0, :]
        return p, v


PRECISE_SPAN_MARGIN_S = 1.0
"""[s] the products must cover this much before the run's start (the signals' transmit times
are up to 0.1 s before reception)."""


@functools.lru_cache(maxsize=4)
def _read_files(orbit_file: str, clock_file: str, stamp: tuple) -> PreciseEphemeris:
    return PreciseEphemeris.from_files(orbit_file, clock_file)


def read_precise(orbit_file: str, clock_file: str = "") -> PreciseEphemeris:
    """:meth:`PreciseEphemeris.from_files`, kept for the process: files read once, keyed by
    their names, sizes and modification times (the scenario's validation and the build read
    the same products).

    Raises:
        OSError, ValueError: as the readers do.
    """
    stamp = tuple((Path(f).stat().st_size, Path(f).stat().st_mtime_ns)
                  for f in (orbit_file, clock_file) if f)
    return _read_files(orbit_file, clock_file, stamp)
