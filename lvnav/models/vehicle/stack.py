"""Mass properties of the stack as it burns and drops its stages.

The stack is a column of axisymmetric elements (stages, fairing, payload) placed by their
*station*: the distance of a point from the nose tip, positive aft. The body frame B has X along
the axis towards the nose, so a point at station ``s`` lies at ``x_B = s_cg - s`` from the
centre of mass.

Assumptions (paper, Conclusion 1.1 "assembly errors"):
- inert structure is a thin cylindrical shell of the element's length and radius; propellant,
  payload and the liquid stage's tanks are uniform solid cylinders; the propellant of the burning
  stage keeps its centroid at the middle of the stage as it burns (a centre-perforated grain
  burning outwards), so only its mass changes;
- the inertia tensor is diagonal in B and axisymmetric (I_yy = I_zz); products of inertia from
  the assembly error's small lateral centre-of-mass offset are neglected;
- configuration ``k`` (1-based) is the stack with stages k..n, with or without the fairing.
"""

from __future__ import annotations

from dataclasses import dataclass

from lvnav.models.vehicle.vehicle_config import Vehicle


@dataclass(frozen=True)
class MassConfiguration:
    """Precomputed sums over the fixed (non-burning) mass of one configuration."""

    fixed_mass_kg: float  # everything but the burning stage's propellant
    fixed_first_moment: float  # sum m s (kg m)
    fixed_second_moment: float  # sum m s^2 (kg m^2)
    fixed_own_Ixx: float  # sum of the elements' own axial inertias (kg m^2)
    fixed_own_Iyy: float  # sum of the elements' own transverse inertias about their centroids
    propellant_station_m: float  # centroid of the burning stage's propellant
    propellant_Ixx_per_kg: float  # r^2 / 2
    propellant_Iyy_per_kg: float  # (3 r^2 + l^2) / 12
    nozzle_pivot_station_m: float
    full_propellant_kg: float


def _shell(mass, top, length, radius):
    s = top + 0.5 * length
    return mass, s, mass * radius**2, mass * (6.0 * radius**2 + length**2) / 12.0


def _solid(mass, top, length, radius):
    s = top + 0.5 * length
    return mass, s, 0.5 * mass * radius**2, mass * (3.0 * radius**2 + length**2) / 12.0


class StackModel:
    """The stack's configurations and their mass properties."""

    def __init__(self, vehicle: Vehicle):
        stages = vehicle.stages
        self.n_stages = len(stages)
        f, pl = vehicle.fairing, vehicle.payload
        self._configs: dict[tuple[int, bool], MassConfiguration] = {}
        for k in range(1, self.n_stages + 1):
            for fairing_on in (True, False):
                parts = []
                for j, st in enumerate(stages, start=1):
                    if j < k:
                        continue
                    r = 0.5 * st.diameter_m
                    parts.append(_shell(st.dry_mass_kg, st.top_station_m, st.length_m, r))
                    if j > k:  # an upper stage with all its propellant
                        parts.append(_solid(st.propellant_mass_kg, st.top_station_m,
                                            st.length_m, r))
                parts.append(_solid(pl.mass_kg, pl.top_station_m, pl.length_m,
                                    0.5 * pl.diameter_m))
                if fairing_on:
                    parts.append(_shell(f.mass_kg, f.top_station_m, f.length_m,
                                        0.5 * f.diameter_m))
                st = stages[k - 1]
                r = 0.5 * st.diameter_m
                self._configs[(k, fairing_on)] = MassConfiguration(
                    fixed_mass_kg=sum(p[0] for p in parts),
                    fixed_first_moment=sum(p[0] * p[1] for p in parts),
                    fixed_second_moment=sum(p[0] * p[1] ** 2 for p in parts),
                    fixed_own_Ixx=sum(p[2] for p in parts),
                    fixed_own_Iyy=sum(p[3] for p in parts),
                    propellant_station_m=st.top_station_m + 0.5 * st.length_m,
                    propellant_Ixx_per_kg=0.5 * r * r,
                    propellant_Iyy_per_kg=(3.0 * r * r + st.length_m**2) / 12.0,
                    nozzle_pivot_station_m=st.top_station_m + st.length_m
                    - st.nozzle_pivot_above_base_m,
                    full_propellant_kg=st.propellant_mass_kg,
                )

    def configuration(self, stage: int, fairing_on: bool) -> MassConfiguration:
        return self._configs[(stage, fairing_on)]

    def full_mass(self, stage: int, fairing_on: bool) -> float:
        """Mass (kg) of configuration ``stage`` with its propellant all loaded."""
        c = self._configs[(stage, fairing_on)]
        return c.fixed_mass_kg + c.full_propellant_kg

    def mass_above(self, stage: int, fairing_on: bool) -> float:
        """Mass (kg) left when stage ``stage`` separates: the next configuration, loaded."""
        if stage >= self.n_stages:
            raise ValueError("the top stage has nothing above it to keep")
        return self.full_mass(stage + 1, fairing_on)

    def properties(self, stage: int, fairing_on: bool, mass_kg: float):
        """Mass properties at the current ``mass_kg`` of configuration ``stage``.

        Returns:
            (propellant_kg, cg_station_m, Ixx, Iyy): the burning stage's remaining propellant
            (clipped to [0, loaded]), the centre of mass station (m from the nose), and the
            axial and transverse moments of inertia about the centre of mass (kg m^2).
        """
        c = self._configs[(stage, fairing_on)]
        mp = mass_kg - c.fixed_mass_kg
        if mp < 0.0:
            mp = 0.0
        elif mp > c.full_propellant_kg:
            mp = c.full_propellant_kg
        m = c.fixed_mass_kg + mp
        s_p = c.propellant_station_m
        first = c.fixed_first_moment + mp * s_p
        s_cg = first / m
        ixx = c.fixed_own_Ixx + mp * c.propellant_Ixx_per_kg
        iyy = (c.fixed_own_Iyy + mp * c.propellant_Iyy_per_kg
               + c.fixed_second_moment + mp * s_p * s_p - m * s_cg * s_cg)
        return mp, s_cg, ixx, iyy
