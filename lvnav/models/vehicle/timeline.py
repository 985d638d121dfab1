"""The staging timeline of one run: ignition, burnout and separation of each solid stage.

The diagram is built per run, so each event's time is known before the simulation starts:
separation comes at this run's burnout (thrust error applied) plus the stage's coast gap, and
the next stage ignites after its ignition delay (the gaps of the VV01 timeline). The plant
drops the spent mass exactly at these instants (DESIGN section 10: events at a known time).
The liquid upper stage's burns are commanded, so they are not part of this timeline.
"""

from __future__ import annotations

from dataclasses import dataclass

from lvnav.messages import StageEvent
from lvnav.models.vehicle.propulsion import SolidMotor
from lvnav.models.vehicle.vehicle_config import Vehicle


@dataclass(frozen=True)
class StageTiming:
    """Event times (s from lift-off) of one solid stage."""

    stage: int  # 1-based
    name: str
    ignition_s: float
    burnout_s: float
    separation_s: float


@dataclass(frozen=True)
class Timeline:
    solid_stages: tuple[StageTiming, ...]
    fairing_jettison_s: float

    @classmethod
    def build(cls, vehicle: Vehicle, motors: list[SolidMotor]) -> Timeline:
        """From the vehicle data and this run's solid motors (one per solid stage, in order)."""
        t = 0.0
        timings = []
        for k, (stage, motor) in enumerate(zip(vehicle.stages, motors, strict=False), start=1):
            ignition = t + (stage.ignition_delay_s if k > 1 else 0.0)
            burnout = ignition + motor.burn_time_s
            separation = burnout + stage.separation_delay_s
            timings.append(StageTiming(k, stage.name, ignition, burnout, separation))
            t = separation
        f = vehicle.fairing
        if f.jettison_stage <= len(timings):
            jettison = timings[f.jettison_stage - 1].ignition_s + f.jettison_delay_s
        else:  # jettisoned during the liquid stage: after its ignition delay
            top = vehicle.stages[f.jettison_stage - 1]
            jettison = t + top.ignition_delay_s + f.jettison_delay_s
        return cls(tuple(timings), jettison)

    def upper_stage_ready_s(self, vehicle: Vehicle) -> float:
        """Earliest ignition of the liquid upper stage: last separation + its ignition delay."""
        return self.solid_stages[-1].separation_s + vehicle.stages[-1].ignition_delay_s

    def events(self) -> list[StageEvent]:
        """The timeline's events in time order, named as in the VV01 timeline (snake_case)."""
        out = []
        for st in self.solid_stages:
            key = st.name.lower()
            out.append(StageEvent("lift_off" if st.stage == 1 else f"{key}_ignition",
                                  st.ignition_s))
            out.append(StageEvent(f"{key}_burnout", st.burnout_s))
            out.append(StageEvent(f"{key}_separation", st.separation_s))
        out.append(StageEvent("fairing_jettison", self.fairing_jettison_s))
        return sorted(out, key=lambda e: e.t_s)
