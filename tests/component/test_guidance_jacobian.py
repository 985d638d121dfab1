"""Guidance's terminal steering with ``jacobian_refresh_cycles``: the finite-difference
Jacobian at every major cycle by default, or reused between refreshes (chord steps)."""

import copy
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from lvnav import messages as msg
from lvnav.builder import guidance_targets, launch_frame
from lvnav.control import steering
from lvnav.control.guidance import Guidance, Phase, Programme, _Memory
from lvnav.control.steering import SteeringFrame, params_from_direction
from lvnav.control.vehicle_model import NominalVehicle

Q = np.array([1.0, 0.0, 0.0, 0.0])


def _guidance(vv01, refresh_cycles):
    config = copy.deepcopy(vv01.guidance)
    config.jacobian_refresh_cycles = refresh_cycles
    frame, _ = launch_frame(vv01.launch)
    vehicle = NominalVehicle.from_vehicle(vv01.vehicle)
    targets = guidance_targets(config, vv01.target_orbit, frame)
    programme = Programme(np.array([0.0, 1.0]), np.tile(Q, (2, 1)))
    guidance = Guidance(config, targets, vehicle, programme, frame, 0.1, 0.05,
                        upper_stage_ignition_delay_s=5.0,
                        max_slew_rate_rad_s=math.radians(3.0))
    return guidance, vehicle, frame, targets


def _fly_major_cycles(vv01, refresh_cycles, n_cycles, monkeypatch):
    """Steer for ``n_cycles`` major cycles from a state early in the second stage's burn (the
    navigation held fixed); per major cycle, (rows predicted, Jacobian age)."""
    guidance, vehicle, frame, targets = _guidance(vv01, refresh_cycles)
    rows = []
    predict = steering.predict

    def counting(p_I, v_I, t0, tf, params, *args, **kwargs):
        rows.append(np.atleast_2d(params).shape[0])
        return predict(p_I, v_I, t0, tf, params, *args, **kwargs)

    monkeypatch.setattr(steering, "predict", counting)
    t0 = vehicle.timeline.solid_stages[0].separation_s + 5.0
    p_L, v_L = np.array([1.2e5, 9e4, 0.0]), np.array([2400.0, 900.0, 0.0])
    p_I = np.array(frame.p_IL_I) + np.array(frame.R_IL) @ p_L
    v_I = np.array(frame.R_IL) @ v_L
    steer = SteeringFrame.at(p_I, targets.terminal.plane_normal_I, t0)
    params = params_from_direction(v_I / np.linalg.norm(v_I), steer)
    sim = Simulator(guidance)
    ctx = sim.get_mutable_context()
    ctx.SetTime(t0)
    nav = msg.NavSolution.make(t0, p_L, v_L, Q, np.zeros(3), source="test")
    guidance.GetInputPort("nav_solution").FixValue(ctx, nav)
    ctx.get_mutable_abstract_state(0).set_value(
        _Memory(phase=Phase.STEERING, frame=steer, params=params))
    sim.Initialize()
    ages = []
    for k in range(n_cycles):
        before = len(rows)
        sim.AdvanceTo(t0 + k + 1.0)
        mem = ctx.get_abstract_state(0).get_value()
        ages.append((sum(rows[before:]), mem.jacobian_age))
    return ages, mem


def test_default_computes_the_jacobian_at_every_major_cycle(vv01, monkeypatch):
    """refresh 1: after the first cycle's full solve, five predictions per major cycle."""
    cycles, mem = _fly_major_cycles(vv01, 1, 4, monkeypatch)
    assert cycles[0][0] % 5 == 0 and cycles[0][0] >= 5  # the first solve: Newton iterations
    assert cycles[1:] == [(5, 0)] * 3
    assert mem.jacobian.shape == (4, 4)


def test_refresh_cycles_reuse_the_jacobian_in_between(vv01, monkeypatch):
    """refresh 3: a fresh Jacobian (five predictions), then two chord steps (one each) on it,
    and again (convergence: tests/unit/test_steering.py and the flights)."""
    cycles, mem = _fly_major_cycles(vv01, 3, 7, monkeypatch)
    assert cycles[1:] == [(5, 0), (1, 1), (1, 2), (5, 0), (1, 1), (1, 2)]
    assert mem.jacobian.shape == (4, 4)


@pytest.mark.parametrize("bad", [0, -1, 2.5])
def test_refresh_cycles_must_be_a_whole_number_from_one(vv01, bad):
    with pytest.raises(ValueError, match="jacobian_refresh_cycles"):
        _guidance(vv01, bad)
