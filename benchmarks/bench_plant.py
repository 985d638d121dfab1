"""Benchmark: plant derivative evaluations per second, alone and with the outputs of a step.

    python benchmarks/bench_plant.py [--count N] [--repeat R] [--json FILE]

Evaluates the VV01 plant (six_dof) on its own context, in two regimes: in the first stage's
burn inside the atmosphere (thrust, TVC, aerodynamics, wind) and in the upper stage's coast
above the aerodynamic ceiling. Each evaluation first moves the continuous state (two states
alternate, so nothing is reused from the previous evaluation), then either evaluates the time
derivatives alone, or the derivatives and the outputs a logged step reads (truth_state,
sensed_integrals, flight_quantities). The cost of moving the state alone is measured and
subtracted. Reports medians over R repeats (the machine is noisy: quote medians and ratios).
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav.builder import plant_parameters  # noqa: E402
from lvnav.scenario import load_scenario  # noqa: E402
from lvnav.vehicle.plant import LaunchVehiclePlant  # noqa: E402

OUTPUTS = ("truth_state", "sensed_integrals", "flight_quantities")


def _context(plant, params, t_s: float, altitude_m: float, stage: int):
    """A context at ``t_s``, ``altitude_m`` above the pad, flying ``stage``, with commands."""
    ctx = plant.CreateDefaultContext()
    x = np.array(params.initial_state)
    r = np.linalg.norm(x[0:3])
    x[0:3] *= (r + altitude_m) / r
    x[3:6] += 0.5 * x[0:3] / np.linalg.norm(x[0:3]) * min(altitude_m, 2000.0)
    x[10:13] = [0.001, 0.002, -0.003]
    ctx.SetTime(t_s)
    ctx.SetContinuousState(x)
    ctx.SetDiscreteState(0, np.array([float(stage), 0.0 if stage > 1 else 1.0]))
    plant.GetInputPort("tvc_deflection").FixValue(ctx, np.array([0.01, -0.005]))
    plant.GetInputPort("roll_torque").FixValue(ctx, np.array([10.0]))
    plant.GetInputPort("racs_torque").FixValue(ctx, np.array([1.0, 2.0, 3.0]))
    plant.GetInputPort("engine_command").FixValue(ctx, np.array([0.0]))
    plant.GetInputPort("attitude_command").FixValue(ctx, np.array([1.0, 0, 0, 0, 0, 0, 0]))
    return ctx, x


def _seconds(plant, ctx, x, count: int, outputs: tuple[str, ...] | None) -> float:
    """CPU seconds for ``count`` state moves, each followed by the evaluations asked for."""
    states = (x, x * (1.0 + 1e-12))
    ports = [plant.GetOutputPort(name) for name in outputs or ()]
    t0 = time.process_time()
    for i in range(count):
        ctx.SetContinuousState(states[i & 1])
        if outputs is None:
            continue
        plant.EvalTimeDerivatives(ctx)
        for port in ports:
            port.Eval(ctx)
    return time.process_time() - t0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "vv01_lares.yaml"))
    p.add_argument("--count", type=int, default=20000)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", help="write the figures to this file")
    args = p.parse_args()
    scenario = load_scenario(args.scenario, ["simulation.plant_mode=six_dof"])
    params = plant_parameters(scenario.vehicle, scenario.environment, scenario.dispersions,
                              scenario.launch, scenario.simulation.plant_mode, scenario.seed)
    plant = LaunchVehiclePlant(params)
    regimes = {"first_stage_burn_10km": (30.0, 10e3, 1), "upper_stage_coast": (600.0, 500e3, 4)}
    figures = {}
    for regime, (t_s, altitude_m, stage) in regimes.items():
        ctx, x = _context(plant, params, t_s, altitude_m, stage)
        runs = {"state_only": [], "derivatives": [], "step_outputs": []}
        for _ in range(args.repeat):
            runs["state_only"].append(_seconds(plant, ctx, x, args.count, None))
            runs["derivatives"].append(_seconds(plant, ctx, x, args.count, ()))
            runs["step_outputs"].append(_seconds(plant, ctx, x, args.count, OUTPUTS))
        base = statistics.median(runs["state_only"])
        row = {}
        for name in ("derivatives", "step_outputs"):
            us = (statistics.median(runs[name]) - base) / args.count * 1e6
            row[f"{name}_us"] = round(us, 2)
            row[f"{name}_per_s"] = round(1e6 / us)
        figures[regime] = row
        print(f"{regime}: derivatives {row['derivatives_us']:.1f} us "
              f"({row['derivatives_per_s']}/s); derivatives + {', '.join(OUTPUTS)} "
              f"{row['step_outputs_us']:.1f} us ({row['step_outputs_per_s']}/s)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
