"""Fly a built diagram with Drake's ``Simulator``: the integrator the scenario names, the run
started on the pad, advanced from one staging event of its timeline to the next (the truth
state captured just before each event's update) to the end of the run.

The simulation ends at ``simulation.end_time_s``, or, when guidance has planned the 4th stage's
burns and ``simulation.extend_past_injection`` holds, 5 s after the last of them, so that the
final orbit is the one the injection leaves. :mod:`lvnav.simulation` reads the results of a
flight; :mod:`lvnav.programmes` flies the nominal runs its programmes come from.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from lvnav.builder import BuiltDiagram
from lvnav.messages import StageEvent

AFTER_LAST_BURN_S = 5.0
"""[s] how long a run goes on after the last planned upper-stage burn."""


def simulator_for(built: BuiltDiagram) -> Simulator:
    """A ``Simulator`` of the diagram with the plant on the pad at the run's start and the
    integrator of ``simulation`` (in fixed steps of ``max_step_s`` with ``fixed_step``, and
    always for runge_kutta2, which has no error estimate; else error-controlled to
    ``accuracy``), initialized."""
    sim = built.scenario.simulation
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    context.SetTime(built.params.start_time_s)
    built.plant.set_initial_state(built.plant.GetMyMutableContextFromRoot(context))
    integrator = ResetIntegratorFromFlags(simulator, sim.integrator, sim.max_step_s)
    if sim.fixed_step or sim.integrator == "runge_kutta2":  # runge_kutta2 has no error estimate
        integrator.set_fixed_step_mode(True)
    else:
        integrator.set_target_accuracy(sim.accuracy)
    simulator.Initialize()
    return simulator


def truth_now(built: BuiltDiagram, context) -> np.ndarray:
    """The plant's ``truth_state`` in the diagram's ``context``, a copy."""
    plant = built.plant
    return plant.GetOutputPort("truth_state").Eval(plant.GetMyContextFromRoot(context)).copy()


@dataclass
class Flight:
    """A flown diagram: its simulator (whose context holds the logs), the staging events of the
    timeline it passed, the truth state just before each, and the time it ended."""

    simulator: Simulator
    timeline_events: list[StageEvent]
    event_states: dict[str, np.ndarray]
    end_s: float


def fly(built: BuiltDiagram, progress: Callable[[float, float], None] | None = None) -> Flight:
    """Simulate ``built`` to ``simulation.end_time_s``, or further: to 5 s past the last burn
    of the upper stage's injection plan when guidance has planned one ending later.

    Args:
        progress: optional callable ``progress(t_s, end_s)`` called between segments.
    """
    scenario = built.scenario
    simulator = simulator_for(built)
    context = simulator.get_mutable_context()
    start = built.params.start_time_s
    end = scenario.simulation.end_time_s
    timeline_events = [e for e in built.params.timeline.events() if start <= e.t_s <= end]
    event_states: dict[str, np.ndarray] = {}
    for ev in timeline_events:
        simulator.AdvanceTo(ev.t_s)
        event_states[ev.name] = truth_now(built, context)
        if progress is not None:
            progress(ev.t_s, end)
    simulator.AdvanceTo(end)
    guidance = built.systems.get("Guidance")
    if guidance is not None and scenario.simulation.extend_past_injection:
        plan = guidance.GetOutputPort("injection_plan").Eval(
            guidance.GetMyContextFromRoot(context))
        if plan is not None and plan.burns[-1].end_s + AFTER_LAST_BURN_S > end:
            end = plan.burns[-1].end_s + AFTER_LAST_BURN_S
            simulator.AdvanceTo(end)
    return Flight(simulator, timeline_events, event_states, end)
