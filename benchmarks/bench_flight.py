"""Benchmark: one VV01 flight, wall time and real-time factor.

    python benchmarks/bench_flight.py --mode kinematic   # the open-loop flight (all 4 stages)
    python benchmarks/bench_flight.py --mode six_dof     # closed loop, to the last AVUM burn
    python benchmarks/bench_flight.py --set navigation=gsp   # ... flown on the GSP navigator
    (the reference scenario flies the SINS; navigation=perfect flies the truth)
    options: [--repeat N] [--profile] [--set field=value ...]

Reports the median and spread over N runs (the machine is noisy: quote medians and ratios) of
the simulation alone (build + simulate, as `lvnav run` does before writing files), and with
--profile the functions the time goes to (cProfile, sorted by own time).
"""

import argparse
import cProfile
import pstats
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav.scenario import load_scenario  # noqa: E402
from lvnav.simulation import run  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "vv01_lares.yaml"))
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--profile", action="store_true")
    p.add_argument("--mode", choices=("kinematic", "six_dof"), default="six_dof")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    args = p.parse_args()
    mode = [f"simulation.plant_mode={args.mode}"]
    if args.mode == "kinematic":  # the open-loop schedule ends with the AVUM's second burn
        mode.append("simulation.end_time_s=3100")
    scenario = load_scenario(args.scenario, mode + args.overrides)
    run(scenario)  # warm up: imports, the atmosphere table
    walls, sim = [], 0.0
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        result = run(scenario)
        walls.append(time.perf_counter() - t0)
        sim = result.sim_time_s
    med = statistics.median(walls)
    print(f"scenario {scenario.name} ({args.mode}, navigation {scenario.navigation}): "
          f"simulated {sim:.0f} s")
    print(f"wall time: median {med:.2f} s over {args.repeat} runs "
          f"(min {min(walls):.2f}, max {max(walls):.2f})")
    print(f"real-time factor: median {sim / med:.0f}x")
    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        run(scenario)
        prof.disable()
        stats = pstats.Stats(prof)
        total = stats.total_tt
        print(f"\nprofile (cProfile adds overhead; own time of the top functions, "
              f"{total:.2f} s total):")
        stats.sort_stats("tottime").print_stats(15)
    return 0


if __name__ == "__main__":
    sys.exit(main())
