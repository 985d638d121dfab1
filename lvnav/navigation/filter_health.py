"""An onboard filter's watch over its own health: its innovations and its covariance.

Each onboard Kalman filter (the loose and tight integration filters,
:mod:`lvnav.navigation.integration_filter`, and the receiver's own,
:class:`lvnav.navigation.gps_pvt.GpsNavigator`) carries a :class:`HealthMonitor`'s vector in
its state and feeds it what the filter itself sees, never the truth:

- ``nis_high``, ``nis_low``: the sum of the NIS of the accepted measurements over a sliding
  window of the last ``nis_window_epochs`` epochs with measurements, against the two-sided
  chi-square bounds of probability ``nis_probability`` for the window's degrees of freedom (a
  consistent filter's NIS sum is chi-square; too high: the filter trusts itself too much or a
  fault passes its gate; too low: it is pessimistic). Tested once the window is full; the
  low bound only with ``nis_low_alarm`` (off by default: the receiver's filter is pessimistic
  by design on the pad, its consider states and pad multipath allowance giving a NIS of about
  0.5 per dof there, VV01 seed 1, which would raise it on every run).
- ``covariance``: a diagonal element of the covariance not positive (or not finite), or a
  position or velocity sigma above its ceiling (``max_position_sigma_m``,
  ``max_velocity_sigma_m_s``, per axis): the filter no longer knows where it is.
- ``divergence``: ``divergence_epochs`` epochs in a row whose measurements were all rejected
  by the gate, or whose NIS was beyond ``divergence_nis_factor`` times the high bound of its
  dof: the filter and its measurements have parted (the gate keeps it from ever coming back,
  or there is no gate and it follows fixes kilometres off). An epoch whose NIS is merely high
  does not count: a filter whose error models are too optimistic (the real ionosphere above
  the vehicle, say) raises ``nis_high``, and restarting it would not mend its models.

The monitor only reports (its ``active`` bit mask and the time each alarm was first raised);
what a filter does about an alarm is its own (the receiver restarts on ``divergence``).

The monitor's vector: the window's NIS and degrees of freedom (a ring), its head, the run of
bad epochs, the active alarms' bit mask and each alarm's first time (inf: never).
"""

from __future__ import annotations

import math

import numpy as np

ALARMS = ("nis_high", "nis_low", "covariance", "divergence")
"""The alarms, in the order of their bits (bit k = 2^k) and of their first times."""
NIS_HIGH, NIS_LOW, COVARIANCE, DIVERGENCE = (1 << k for k in range(len(ALARMS)))


def alarm_names(mask: float) -> list[str]:
    """The alarms of a bit mask (a float of a state or status vector)."""
    m = int(round(mask)) if math.isfinite(mask) else 0
    return [name for k, name in enumerate(ALARMS) if m & (1 << k)]


class HealthMonitor:
    """The health watch of one filter (module docstring), on a plain vector the filter keeps
    in its own state (:meth:`initial`; :meth:`epoch` and :meth:`covariance` update it in
    place).

    Args:
        nis_window_epochs: the NIS window, epochs with accepted measurements.
        nis_probability: the two-sided probability of the window's chi-square bounds.
        max_position_sigma_m, max_velocity_sigma_m_s: the sigma ceilings, per axis.
        divergence_epochs: bad epochs in a row that raise ``divergence``.
        divergence_nis_factor: an epoch's NIS beyond this many times its bound is bad.
        nis_low_alarm: test the window's low bound too.
    """

    def __init__(self, nis_window_epochs: int = 10, nis_probability: float = 0.999,
                 max_position_sigma_m: float = 1.0e4, max_velocity_sigma_m_s: float = 100.0,
                 divergence_epochs: int = 5, nis_low_alarm: bool = False,
                 divergence_nis_factor: float = 10.0):
        if int(nis_window_epochs) < 1:
            raise ValueError(f"nis_window_epochs must be >= 1, got {nis_window_epochs}")
        if not 0.0 < nis_probability < 1.0:
            raise ValueError(f"nis_probability must lie in (0, 1), got {nis_probability}")
        self.window = int(nis_window_epochs)
        self.tail = 0.5 * (1.0 - float(nis_probability))
        self.max_sigma = (float(max_position_sigma_m), float(max_velocity_sigma_m_s))
        self.divergence_epochs = int(divergence_epochs)
        self.divergence_nis_factor = float(divergence_nis_factor)
        self.nis_low_alarm = bool(nis_low_alarm)
        w = self.window
        self._nis = slice(0, w)
        self._dof = slice(w, 2 * w)
        self._head, self._run, self._active = 2 * w, 2 * w + 1, 2 * w + 2
        self._first = slice(2 * w + 3, 2 * w + 3 + len(ALARMS))
        self.size = 2 * w + 3 + len(ALARMS)

    @classmethod
    def from_config(cls, config) -> HealthMonitor:
        """The monitor of a :class:`lvnav.navigation.filter_config.FilterHealthConfig`
        (None: the defaults)."""
        if config is None:
            return cls()
        return cls(config.nis_window_epochs, config.nis_probability,
                   config.max_position_sigma_m, config.max_velocity_sigma_m_s,
                   config.divergence_epochs, config.nis_low_alarm,
                   config.divergence_nis_factor)

    def initial(self) -> np.ndarray:
        """The vector of a filter that has seen nothing."""
        h = np.zeros(self.size)
        h[self._first] = math.inf  # never (not nan: a state compares equal to itself)
        return h

    # -- reading ----------------------------------------------------------------------------

    def active(self, h) -> float:
        """The bit mask of the alarms active now."""
        return float(h[self._active])

    def first_times(self, h) -> np.ndarray:
        """Each alarm's first time (ALARMS order; inf: never raised), a copy."""
        return np.array(h[self._first], dtype=float)

    def window_nis(self, h) -> tuple[float, float]:
        """(the window's NIS sum, its degrees of freedom)."""
        return float(np.sum(h[self._nis])), float(np.sum(h[self._dof]))

    def nis_bounds(self, dof: float) -> tuple[float, float]:
        """The two-sided chi-square bounds (low, high) of a NIS sum with dof degrees."""
        from scipy.special import chdtri  # deferred: importing lvnav loads no scipy

        return float(chdtri(dof, 1.0 - self.tail)), float(chdtri(dof, self.tail))

    # -- updating ---------------------------------------------------------------------------

    def epoch(self, h, t: float, nis: float, dof: float, offered: int, accepted: int) -> None:
        """One epoch's measurements: ``offered`` to the gate, ``accepted`` by it, with the
        accepted ones' NIS sum and degrees of freedom. An epoch with none offered changes
        nothing."""
        if offered <= 0:
            return
        mask = int(h[self._active]) & ~(NIS_HIGH | NIS_LOW | DIVERGENCE)
        if accepted > 0 and dof > 0:
            k = int(h[self._head]) % self.window
            h[self._nis.start + k] = nis
            h[self._dof.start + k] = dof
            h[self._head] = (k + 1) % self.window
        total, total_dof = self.window_nis(h)
        full = bool(np.all(h[self._dof] > 0.0))
        if full:
            low, high = self.nis_bounds(total_dof)
            if total > high:
                mask |= NIS_HIGH
            elif total < low and self.nis_low_alarm:
                mask |= NIS_LOW
        bad = accepted == 0 or (
            dof > 0 and nis > self.divergence_nis_factor * self.nis_bounds(dof)[1])
        h[self._run] = h[self._run] + 1.0 if bad else 0.0
        if h[self._run] >= self.divergence_epochs:
            mask |= DIVERGENCE
        self._set(h, t, mask)

    def covariance(self, h, t: float, P, P_pv) -> None:
        """The covariance check: P's diagonal positive and finite, and the 6x6 (position,
        velocity) block's sigmas (m, m/s) under their ceilings."""
        d = np.diag(np.asarray(P))
        s = np.diag(np.asarray(P_pv))
        ok = bool(np.all(np.isfinite(d)) and np.all(d > 0.0) and np.all(np.isfinite(s)))
        if ok:
            sig = np.sqrt(np.maximum(s, 0.0))
            ok = bool(np.all(sig[:3] <= self.max_sigma[0])
                      and np.all(sig[3:6] <= self.max_sigma[1]))
        mask = int(h[self._active]) & ~COVARIANCE
        self._set(h, t, mask if ok else mask | COVARIANCE)

    def reset_window(self, h) -> None:
        """Forget the NIS window and the run of bad epochs (a filter that restarts); the
        first times stay."""
        h[self._nis] = 0.0
        h[self._dof] = 0.0
        h[self._head] = 0.0
        h[self._run] = 0.0
        h[self._active] = float(int(h[self._active]) & ~(NIS_HIGH | NIS_LOW | DIVERGENCE))

    def _set(self, h, t, mask: int) -> None:
        h[self._active] = float(mask)
        for k in range(len(ALARMS)):
            if mask & (1 << k) and not math.isfinite(h[self._first.start + k]):
                h[self._first.start + k] = t


__all__ = ["ALARMS", "COVARIANCE", "DIVERGENCE", "NIS_HIGH", "NIS_LOW", "HealthMonitor",
           "alarm_names"]
