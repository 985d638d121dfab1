"""Benchmark: CPU cost of one autopilot sample, one TVC sample and one guidance cycle.

    python benchmarks/bench_control.py [--count N] [--repeat R] [--json FILE]

Builds the VV01 autopilot, TVC actuator and guidance from the scenario and calls their update
callbacks (the Python work of one event, without the simulator's bookkeeping around it) on
fixed inputs:

- autopilot: a first-stage sample in the atmosphere (nozzle, aerodynamic stiffness), a
  second-stage sample above the ceiling (nozzle), an upper-stage burn (RACS with integral
  action) and a coast (RACS, rate-limited slew);
- TVC: a sample that moves both nozzle axes;
- guidance: one terminal-steering cycle early in the second stage's burn (the Newton step: a
  prediction of five trajectories to the third stage's burnout), a cycle between two solves,
  the Newton step alone, the prediction alone, and a chord step (the Newton step on a reused
  Jacobian, ``guidance.jacobian_refresh_cycles`` > 1: one prediction).

Reports medians over R repeats of N calls (the machine is noisy: quote medians and ratios).
"""

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav import messages as msg  # noqa: E402
from lvnav.builder import actuator_limits, guidance_targets, launch_frame  # noqa: E402
from lvnav.control.autopilot import Autopilot  # noqa: E402
from lvnav.control.guidance import Guidance, Phase, Programme, _Memory  # noqa: E402
from lvnav.control.steering import (  # noqa: E402
    SteeringFrame,
    newton_step,
    params_from_direction,
    predict,
    solve,
)
from lvnav.control.tvc import TvcActuator  # noqa: E402
from lvnav.control.vehicle_model import NominalVehicle  # noqa: E402
from lvnav.frames import quat_from_axis_angle, quat_multiply  # noqa: E402
from lvnav.scenario import load_scenario  # noqa: E402

Q_CMD = np.array([0.9, 0.1, -0.3, 0.3]) / np.linalg.norm([0.9, 0.1, -0.3, 0.3])


def _per_call_us(call, count: int, repeat: int) -> float:
    """Median over ``repeat`` runs of the CPU time of one of ``count`` calls, us."""
    runs = []
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(count):
            call()
        runs.append(time.process_time() - t0)
    return statistics.median(runs) / count * 1e6


def _flight_state(frame, downrange_m, altitude_m, v_L):
    """(p_L, v_L) of a point ``downrange_m`` along X_L and ``altitude_m`` up, at velocity v_L."""
    p_L = np.array([downrange_m, altitude_m, 0.0])
    return p_L, np.asarray(v_L, dtype=float)


def _autopilot_cases(scenario, vehicle, frame):
    ap = Autopilot(scenario.autopilot, vehicle, frame, 0.02, 0.0)
    err = quat_multiply(Q_CMD, quat_from_axis_angle([0.3, 1.0, 0.5], math.radians(1.5)))
    cases = {
        "first_stage_10km": (30.0, 0.0, _flight_state(frame, 2e3, 10e3, [150.0, 600.0, 5.0])),
        "second_stage_burn": (150.0, 0.0,
                              _flight_state(frame, 1e5, 9e4, [2500.0, 900.0, 10.0])),
        "upper_stage_burn": (600.0, 1.0,
                             _flight_state(frame, 1e6, 4e5, [7500.0, -100.0, 30.0])),
        "coast_slew": (300.0, 0.0, _flight_state(frame, 5e5, 2e5, [5000.0, 500.0, 20.0])),
    }
    calls = {}
    for name, (t, throttle, (p_L, v_L)) in cases.items():
        ctx = ap.CreateDefaultContext()
        ctx.SetTime(t)
        cmd = np.concatenate([Q_CMD, [0.001, -0.002, 0.0005], [throttle, 2.0]])
        ap.GetInputPort("guidance_command").FixValue(ctx, cmd)
        nav = msg.NavSolution.make(t, p_L, v_L, err, [0.01, -0.02, 0.005], source="bench")
        ap.GetInputPort("nav_solution").FixValue(ctx, nav)
        ctx.SetDiscreteState(ap.EvalUniquePeriodicDiscreteUpdate(ctx))  # a nonzero integral
        out = ctx.get_discrete_state().Clone()
        calls[f"autopilot_{name}"] = (lambda ap=ap, ctx=ctx, out=out: ap._update(ctx, out))
    return calls


def _tvc_call(scenario, vehicle):
    limits = actuator_limits(scenario.vehicle, vehicle.timeline)
    act = TvcActuator(limits, 0.02, scenario.autopilot.tvc_time_constant_s, 0.0)
    ctx = act.CreateDefaultContext()
    ctx.SetTime(30.0)
    act.GetInputPort("tvc_command").FixValue(ctx, np.array([0.01, -0.004]))
    ctx.SetDiscreteState(act.EvalUniquePeriodicDiscreteUpdate(ctx))
    out = ctx.get_discrete_state().Clone()
    return lambda: act._update(ctx, out)


def _guidance_calls(scenario, vehicle, frame):
    targets = guidance_targets(scenario.guidance, scenario.target_orbit, frame)
    programme = Programme(np.array([0.0, 1.0]), np.tile(Q_CMD, (2, 1)))
    guidance = Guidance(scenario.guidance, targets, vehicle, programme, frame, 0.1, 0.005,
                        upper_stage_ignition_delay_s=scenario.vehicle.stages[-1].ignition_delay_s,
                        max_slew_rate_rad_s=math.radians(scenario.autopilot.racs_max_rate_deg_s))
    t = vehicle.timeline.solid_stages[0].separation_s + 10.0
    tf = vehicle.timeline.solid_stages[-1].burnout_s
    p_L, v_L = _flight_state(frame, 1.2e5, 9e4, [2400.0, 900.0, 0.0])
    p_I = np.array(frame.p_IL_I) + np.array(frame.R_IL) @ p_L
    v_I = np.array(frame.R_IL) @ v_L
    steer = SteeringFrame.at(p_I, targets.terminal.plane_normal_I, t - 10.0)
    accel = guidance._thrust_acceleration
    params = params_from_direction(v_I / np.linalg.norm(v_I), steer)
    params, norm = solve(p_I, v_I, t, tf, params, steer, targets.terminal, accel)
    trial = np.vstack([params, params + np.diag([1e-4, 1e-6, 1e-5, 1e-7])])
    step = newton_step(p_I, v_I, t, tf, params, steer, targets.terminal, accel)
    jacobian = step[2] if len(step) > 2 else None  # a tree before the chord step: none
    ctx = guidance.CreateDefaultContext()
    ctx.SetTime(t)
    nav = msg.NavSolution.make(t, p_L, v_L, Q_CMD, np.zeros(3), source="bench")
    guidance.GetInputPort("nav_solution").FixValue(ctx, nav)
    mem = _Memory(phase=Phase.STEERING, frame=steer, params=params, last_solve_s=t - 1.0,
                  last_v_I=v_I - 0.1 * (v_I / np.linalg.norm(v_I)), last_t_s=t - 0.1,
                  residual=norm)
    ctx.get_mutable_abstract_state(0).set_value(mem)
    scratch = ctx.Clone()  # its state receives the updates; ctx stays as set
    # a cycle between two solves (guidance runs at 10 Hz, the Newton step once a second)
    minor = ctx.Clone()
    minor.get_mutable_abstract_state(0).set_value(replace(mem, last_solve_s=t - 0.1))
    calls = {
        "guidance_cycle": lambda: guidance._update(ctx, scratch.get_mutable_state()),
        "guidance_minor_cycle": lambda: guidance._update(minor, scratch.get_mutable_state()),
        "newton_step": lambda: newton_step(p_I, v_I, t, tf, params, steer, targets.terminal,
                                           accel),
        "predict_5": lambda: predict(p_I, v_I, t, tf, trial, steer, accel),
    }
    if jacobian is not None:
        calls["chord_step"] = lambda: newton_step(p_I, v_I, t, tf, params, steer,
                                                  targets.terminal, accel, jacobian=jacobian)
    return calls, tf - t


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "vv01_lares.yaml"))
    p.add_argument("--count", type=int, default=5000, help="calls per repeat (autopilot, TVC)")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", help="write the figures to this file")
    args = p.parse_args()
    scenario = load_scenario(args.scenario)
    vehicle = NominalVehicle.from_vehicle(scenario.vehicle)
    frame, _ = launch_frame(scenario.launch)
    figures = {}
    calls = _autopilot_cases(scenario, vehicle, frame)
    calls["tvc"] = _tvc_call(scenario, vehicle)
    for name, call in calls.items():
        figures[f"{name}_us"] = round(_per_call_us(call, args.count, args.repeat), 2)
        print(f"{name}: {figures[f'{name}_us']:.2f} us per call")
    guidance, span = _guidance_calls(scenario, vehicle, frame)
    count = max(1, args.count // 250)
    for name, call in guidance.items():
        n = count if name != "guidance_minor_cycle" else args.count // 10
        figures[f"{name}_ms"] = round(_per_call_us(call, n, args.repeat) / 1e3, 3)
        print(f"{name}: {figures[f'{name}_ms']:.3f} ms per call (prediction over {span:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
