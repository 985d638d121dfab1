"""The onboard software's model of its own vehicle: nominal thrust, mass and control authority.

Guidance and the autopilot know the vehicle only as designed: the nominal thrust tables and
staging timeline, the nominal mass history, the nominal moment arm of the nozzle and inertia,
and the nominal aerodynamic instability. They never see this run's thrust, misalignment or
assembly errors; the closed loop has to absorb them. Tabulated once on a time grid at build time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lvnav.models.vehicle.aerodynamics import AeroModel
from lvnav.models.vehicle.propulsion import SolidMotor, liquid_mass_flow
from lvnav.models.vehicle.stack import StackModel
from lvnav.models.vehicle.timeline import Timeline
from lvnav.models.vehicle.vehicle_config import Vehicle

_DT_S = 0.1


@dataclass(frozen=True)
class NominalVehicle:
    """Nominal schedules against time from lift-off, on a regular grid of ``_DT_S``.

    Attributes (arrays over ``t_s``): vacuum thrust (N), mass (kg), nozzle moment arm (pivot
    behind the centre of mass, m), transverse and axial inertia (kg m^2), centre-of-mass station
    (m from the nose), with ``stage`` the stage index flying.
    """

    t_s: np.ndarray
    thrust_N: np.ndarray
    mass_kg: np.ndarray
    arm_m: np.ndarray
    Iyy: np.ndarray
    Ixx: np.ndarray
    cg_station_m: np.ndarray
    stage: np.ndarray
    timeline: Timeline
    motors: tuple[SolidMotor, ...]
    upper_stage_thrust_N: float
    upper_stage_mass_flow_kg_s: float
    upper_stage_mass_kg: float  # the stack after the last solid stage separates
    aero: AeroModel
    stack: StackModel

    @classmethod
    def from_vehicle(cls, v: Vehicle) -> NominalVehicle:
        """The nominal schedules of the vehicle as designed (the scenario's ``vehicle``)."""
        motors = tuple(
            SolidMotor.from_table(st.thrust_time_s, st.vacuum_thrust_N, st.propellant_mass_kg,
                                  st.nozzle_exit_area_m2)
            for st in v.stages if st.kind == "solid")
        timeline = Timeline.build(v, list(motors))
        stack = StackModel(v)
        aero = AeroModel.from_scenario(v.aerodynamics)
        end = timeline.solid_stages[-1].separation_s
        t = np.arange(0.0, end + _DT_S, _DT_S)
        n = len(t)
        thrust, mass, arm = np.zeros(n), np.zeros(n), np.zeros(n)
        iyy, ixx, cg, stage = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, dtype=int)
        for i, ti in enumerate(t):
            k, fairing = _configuration(timeline, len(v.stages), ti)
            m = _nominal_mass(stack, timeline, motors, k, fairing, ti)
            if k <= len(motors):
                tau = ti - timeline.solid_stages[k - 1].ignition_s
                thrust[i] = motors[k - 1].vacuum_thrust(tau)
            _, s_cg, i_xx, i_yy = stack.properties(k, fairing, m)
            arm[i] = stack.configuration(k, fairing).nozzle_pivot_station_m - s_cg
            mass[i], ixx[i], iyy[i], cg[i], stage[i] = m, i_xx, i_yy, s_cg, k
        top = v.stages[-1]
        upper_thrust = top.vacuum_thrust_N[0] if top.kind == "liquid" else 0.0
        upper_flow = liquid_mass_flow(upper_thrust, top.vacuum_isp_s) if upper_thrust else 0.0
        upper_mass = stack.mass_above(len(motors), False) if len(motors) < len(v.stages) else 0.0
        return cls(t, thrust, mass, arm, iyy, ixx, cg, stage, timeline, motors, upper_thrust,
                   upper_flow, upper_mass, aero, stack)

    def index(self, t_s: float) -> int:
        """The grid index at or just before ``t_s`` (clamped)."""
        i = int(t_s / _DT_S)
        return min(max(i, 0), len(self.t_s) - 1)

    def stage_at(self, t_s: float) -> int:
        """The stage flying at ``t_s`` by the nominal timeline (the grid runs past the last
        solid separation, so its last entry is the upper stage)."""
        return int(self.stage[self.index(t_s)])

    def thrust_at(self, t_s: float) -> float:
        """Nominal vacuum thrust (N) of the solid stages at ``t_s``."""
        for st, motor in zip(self.timeline.solid_stages, self.motors, strict=True):
            if st.ignition_s <= t_s <= st.burnout_s:
                return motor.vacuum_thrust(t_s - st.ignition_s)
        return 0.0

    def peak_thrust(self, t_s: float) -> float:
        """The peak nominal vacuum thrust (N) of the solid stage burning at ``t_s`` (0 if none)."""
        for st, motor in zip(self.timeline.solid_stages, self.motors, strict=True):
            if st.ignition_s <= t_s <= st.burnout_s:
                return max(motor.vacuum_thrust_N)
        return 0.0

    def mass_at(self, t_s: float) -> float:
        """Nominal mass (kg) at ``t_s`` (exact table integral of the burning stage)."""
        k, fairing = _configuration(self.timeline, self.stack.n_stages, t_s)
        return _nominal_mass(self.stack, self.timeline, self.motors, k, fairing, t_s)

    def aero_instability(self, t_s: float, mach: float) -> float:
        """``S C_N_alpha (s_cg - s_cp) / I_yy`` (1/(Pa s^2)) at ``t_s`` and ``mach``: the
        unstable pitching acceleration per unit angle of attack and dynamic pressure."""
        i = self.index(t_s)
        alpha = math.radians(2.0)
        _, cn, s_cp = self.aero.coefficients(mach, alpha)
        arm = self.cg_station_m[i] - s_cp
        return self.aero.reference_area_m2 * cn / alpha * arm / self.Iyy[i]


def _configuration(timeline: Timeline, n_stages: int, t_s: float) -> tuple[int, bool]:
    k = 1
    for st in timeline.solid_stages:
        if t_s >= st.separation_s:
            k = st.stage + 1
    return min(k, n_stages), t_s < timeline.fairing_jettison_s


def _nominal_mass(stack, timeline, motors, k, fairing, t_s) -> float:
    if k <= len(motors):
        tau = max(t_s - timeline.solid_stages[k - 1].ignition_s, 0.0)
        return stack.full_mass(k, fairing) - motors[k - 1].propellant_burnt(tau)
    return stack.full_mass(k, fairing)
