"""Rigid-body aerodynamics of the stack: axial and normal force, centre of pressure.

Coefficients come from the scenario's tables against Mach number and total angle of attack
(bilinear interpolation, clamped at the table edges) and act on the velocity relative to the
rotating atmosphere and its wind, with the dispersed density (paper, Conclusion 1.1).

Body axes: X towards the nose. With the air-relative velocity ``v_B = (u, v, w)``:
- the axial force is ``-C_A q S`` along X;
- the normal force ``C_N q S`` acts in the Y-Z plane against the lateral velocity (v, w);
- both act at the centre of pressure station; a pitch-damping moment
  ``C_mq q S l (l / 2V) w_lateral`` opposes the lateral body rate.
The tables are one set for every configuration (the upper stages fly above the dense
atmosphere); the scenario names their sources.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

from lvnav.models.vehicle.vehicle_config import Aerodynamics


def _bracket(xs: tuple[float, ...], x: float) -> tuple[int, float]:
    """Index i and fraction f with x = xs[i] + f (xs[i+1] - xs[i]), clamped to the table."""
    if x <= xs[0]:
        return 0, 0.0
    if x >= xs[-1]:
        return len(xs) - 2, 1.0
    i = bisect_right(xs, x) - 1
    return i, (x - xs[i]) / (xs[i + 1] - xs[i])


@dataclass(frozen=True)
class AeroModel:
    """The aerodynamic tables, in SI, ready for the hot path."""

    reference_area_m2: float
    reference_length_m: float
    mach: tuple[float, ...]
    alpha_rad: tuple[float, ...]
    axial: tuple[tuple[float, ...], ...]
    normal: tuple[tuple[float, ...], ...]
    cp_station_m: tuple[float, ...]
    pitch_damping: float
    ceiling_m: float

    @classmethod
    def from_scenario(cls, a: Aerodynamics) -> AeroModel:
        return cls(
            a.reference_area_m2, a.reference_length_m, tuple(a.mach),
            tuple(math.radians(x) for x in a.alpha_deg),
            tuple(tuple(r) for r in a.axial_force_coefficient),
            tuple(tuple(r) for r in a.normal_force_coefficient),
            tuple(a.center_of_pressure_station_m), a.pitch_damping_coefficient, a.ceiling_m,
        )

    def coefficients(self, mach: float, alpha_rad: float) -> tuple[float, float, float]:
        """(C_A, C_N, centre-of-pressure station m) at a Mach number and total angle of attack."""
        i, fm = _bracket(self.mach, mach)
        j, fa = _bracket(self.alpha_rad, alpha_rad)
        a0, a1 = self.axial[i], self.axial[i + 1]
        n0, n1 = self.normal[i], self.normal[i + 1]
        ga, gm = 1.0 - fa, 1.0 - fm
        ca = gm * (ga * a0[j] + fa * a0[j + 1]) + fm * (ga * a1[j] + fa * a1[j + 1])
        cn = gm * (ga * n0[j] + fa * n0[j + 1]) + fm * (ga * n1[j] + fa * n1[j + 1])
        xcp = gm * self.cp_station_m[i] + fm * self.cp_station_m[i + 1]
        return ca, cn, xcp
