"""Mutations of the reference scenarios: each is accepted, or refused with the one-line error.

A property-based test (Hypothesis) of the loader and the build: it takes one of the files of
scenarios/ and one key of it (at any depth, list elements included), and either drops the
key, gives it a value of another type (a string, an integer, a number, a boolean, null, a
list, a mapping) or, for a number, scales it by 0, -1, 1e308 or NaN. Absurd but well-typed
values (a flight of 1e308 s, rates of 0) must be refused by the validation with a reason,
never hang or fail later.
"""

import contextlib
import copy
import dataclasses
import math
import os
import signal

import pytest
import yaml
from conftest import REPO, SCENARIOS
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from lvnav.builder import assemble
from lvnav.programmes import stage1_programme
from lvnav.scenario import ScenarioError, load_scenario, load_scenario_text, to_yaml
from lvnav.simulation import simulate

SOURCE = "<mutant>"
SafeDumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
REFERENCES = {p.name: yaml.safe_load(p.read_text(encoding="utf-8"))
              for p in sorted(SCENARIOS.glob("*.yaml"))}
OTHER_TYPES = ("text", 7, 2.5, True, None, [1.0], {"x": 1})
SCALES = (0.0, -1.0, 1e308, math.nan)
BUILT: set[str] = set()
"""The scenarios (their YAML) built so far: the same scenario is not built twice."""
SECONDS_PER_EXAMPLE = 60
"""A load, a build or a short flight that takes longer is a hang: the test fails."""


def _paths(node, prefix=()):
    """Every key of the raw YAML data, as the path of keys and list indices to it."""
    items = node.items() if isinstance(node, dict) else (
        enumerate(node) if isinstance(node, list) else ())
    for key, value in items:
        yield (*prefix, key)
        yield from _paths(value, (*prefix, key))


PATHS = [(name, path) for name, data in REFERENCES.items() for path in _paths(data)]


def _get(data, path):
    for key in path:
        data = data[key]
    return data


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@st.composite
def mutations(draw):
    """(file, path, kind, value): drop the key, set another type, or scale a number."""
    name, path = draw(st.sampled_from(PATHS))
    leaf = _get(REFERENCES[name], path)
    options = [("drop", None)]
    options += [("type", v) for v in OTHER_TYPES if type(v) is not type(leaf)]
    if _is_number(leaf):
        options += [("scale", f) for f in SCALES]
    kind, value = draw(st.sampled_from(options))
    fly = draw(st.integers(0, 39)) == 0  # about one mutation in 40 also flies
    return name, path, kind, value, fly


def mutated(name, path, kind, value):
    data = copy.deepcopy(REFERENCES[name])
    parent, key = _get(data, path[:-1]), path[-1]
    if kind == "drop":
        del parent[key]
    elif kind == "type":
        parent[key] = value
    else:
        parent[key] = parent[key] * value
    return data


@contextlib.contextmanager
def at_most(seconds: float):
    """Fail (instead of hanging) if the block takes longer than ``seconds``."""
    def expired(signum, frame):
        raise TimeoutError(f"took more than {seconds} s: a hang")
    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@pytest.fixture(scope="module")
def programme():
    """Stage 1's attitude programme of the reference, which every mutant's diagram is built
    with (computing each mutant's own would fly a nominal run per mutant)."""
    return stage1_programme(load_scenario(SCENARIOS / "vv01_lares.yaml"))


@pytest.fixture(scope="module")
def in_the_repository():
    """vv01_real_gps.yaml names its data files relative to the repository's root."""
    here = os.getcwd()
    os.chdir(REPO)
    yield
    os.chdir(here)


@pytest.mark.slow
@settings(max_examples=500, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(mutation=mutations())
def test_a_mutated_reference_scenario_is_accepted_or_one_line_error(
        mutation, programme, in_the_repository, tmp_path_factory):
    """Each mutation (500, the same ones on every run) is either refused or accepted.

    Refused: ``load_scenario_text`` raises a ``ScenarioError`` and nothing else: one line,
    ``<source>: <field>: <problem>`` (what ``lvnav run`` prints with exit status 2). A number
    scaled by 1e308 or made NaN (an absurd value) must be refused.
    Accepted covers: the loader returns a scenario; ``lvnav.builder.assemble`` builds its whole
    diagram (truth, sensors, onboard, analysis; with the reference's stage 1 programme in the
    six_dof mode) without any exception; its ``to_yaml`` loads again to the same scenario;
    and, for about one mutation in 40, the diagram flies one second (``simulate``, the end
    time set to 1 s) without any exception. No step may take a minute (a hang). A scenario
    built before (a mutation that leaves the reference as it was) is not built again.
    """
    name, path, kind, value, fly = mutation
    absurd = (kind == "scale" and (value == 1e308 or math.isnan(value))
              and _get(REFERENCES[name], path) != 0)
    text = yaml.dump(mutated(name, path, kind, value), Dumper=SafeDumper, sort_keys=False)
    with at_most(SECONDS_PER_EXAMPLE):
        try:
            scenario = load_scenario_text(text, SOURCE, base_dir=SCENARIOS)
        except ScenarioError as e:
            message = str(e)
            assert "\n" not in message and message.startswith(f"{SOURCE}: "), message
            assert e.problem, message
            event("refused")
            return
        assert not absurd, f"{'.'.join(map(str, path))} * {value} was accepted"
        written = to_yaml(scenario)
        assert load_scenario_text(written, SOURCE) == scenario
        six_dof = scenario.simulation.plant_mode != "kinematic"
        if written in BUILT and not fly:  # the reference itself (a default dropped) ...
            event("accepted, built before")
            return
        BUILT.add(written)
        if fly:
            short = dataclasses.replace(scenario, simulation=dataclasses.replace(
                scenario.simulation, end_time_s=1.0, extend_past_injection=False))
            result = simulate(assemble(short, programme if six_dof else None))
            assert result.sim_time_s > 0.0
            event("accepted, built and flown")
        else:
            assemble(scenario, programme if six_dof else None)
            event("accepted and built")
