"""The plant's fixed-step integration against an error-controlled reference.

The reference scenario integrates the truth with fixed steps of the IMU period
(``simulation.fixed_step``, runge_kutta3 in 10 ms steps): every onboard event falls on a step
boundary and no error estimate is computed or acted on. The figure of merit is the issue's:
the truth at Z9 separation (the 3rd stage's terminal point, where the paper measures the
navigation accuracy) within 0.1 m and 1 mm/s of the same closed-loop flight integrated by
runge_kutta5, error-controlled to 1e-10 (steps of at most 10 ms).

Reference: the flight itself integrated to 1e-10 (a numerical reference, not a closed form);
the same seed, so the sensors' noise and the run's errors are the same draws.
"""

import copy
import math

import pytest

from lvnav.simulation import run, summary

pytestmark = pytest.mark.slow  # flies the ascent twice to Z9 separation


def _z9_separation_state(scenario) -> dict:
    s = copy.deepcopy(scenario)
    s.simulation.end_time_s = 348.0
    s.simulation.extend_past_injection = False
    out = summary(run(s))
    assert out["last_event"]["name"] == "z9_separation"
    return out["last_event"]


def test_fixed_step_truth_at_z9_separation_within_0p1_m_and_1_mm_s(vv01):
    scenario = copy.deepcopy(vv01)
    scenario.seed = 1
    sim = scenario.simulation
    assert sim.fixed_step and sim.integrator == "runge_kutta3" and sim.max_step_s == 0.01
    fixed = _z9_separation_state(scenario)
    reference = copy.deepcopy(scenario)
    reference.simulation.integrator = "runge_kutta5"
    reference.simulation.fixed_step = False
    reference.simulation.accuracy = 1e-10
    reference.simulation.max_step_s = 0.01
    ref = _z9_separation_state(reference)
    dp = math.dist(fixed["p_IB_I_m"], ref["p_IB_I_m"])
    dv = math.dist(fixed["v_IB_I_m_s"], ref["v_IB_I_m_s"])
    assert dp < 0.1, f"position at Z9 separation {dp:.4f} m from the 1e-10 reference"
    assert dv < 1e-3, f"velocity at Z9 separation {dv * 1e3:.4f} mm/s from the 1e-10 reference"
