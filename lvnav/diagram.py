"""A scenario's diagram: :func:`build_diagram` composes the subdiagrams of :mod:`lvnav.builder`
with the guidance programme the scenario flies (:mod:`lvnav.programmes`).

The run's random parameters are drawn from the scenario's seed, every system is named so that
the exported graph reads like the paper's functional diagrams, and the truth and the flight
quantities are logged. Diagrams do not pickle: a campaign ships the scenario and builds here,
per run.
"""

import time

from pydrake.systems.framework import Diagram, LeafSystem

from lvnav.builder import BuiltDiagram, assemble
from lvnav.control.guidance import Programme
from lvnav.programmes import stage1_programme, trajectory_programme
from lvnav.scenario import Scenario


def guidance_programme(scenario: Scenario) -> Programme | None:
    """The programme guidance flies (six_dof mode): stage 1's attitude programme, with the
    nominal trajectory of stages 2-3 for the ``trajectory`` algorithm; None in the kinematic
    mode."""
    if scenario.simulation.plant_mode == "kinematic":
        return None
    if scenario.guidance.algorithm == "trajectory":
        return trajectory_programme(scenario)
    return stage1_programme(scenario)


def build_diagram(scenario: Scenario, *,
                  navigator: LeafSystem | Diagram | None = None) -> BuiltDiagram:
    """The diagram of ``scenario``: the plant and what flies it, with loggers.

    Args:
        navigator: a navigator of one's own in place of lvnav's navigation source
            (:func:`lvnav.builder.onboard_diagram`).
    """
    wall0 = time.perf_counter()
    built = assemble(scenario, guidance_programme(scenario), navigator=navigator)
    built.build_wall_time_s = time.perf_counter() - wall0
    return built
