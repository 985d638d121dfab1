"""Benchmark: the cost of the GPS constellation, receiver and receiver filter per simulated second.

    python benchmarks/bench_gps.py [--repeat N] [--set field=value ...]

Flies the VV01 ascent (to 350 s, perfect navigation) with and without `gps.enabled` and reports
the median wall times and their difference per simulated second (the machine is noisy: medians
and ratios), and, with cProfile, the cumulative time of the three GPS systems' updates in one
run with GPS (a direct figure that does not depend on the difference of two noisy medians).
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

ENTRY_POINTS = (("gps_receiver.py", "_update"), ("gps_pvt.py", "_update"),
                ("gps_solution_L.py", "_calc_nav"), ("gps_solution_L.py", "_calc_status"))


def _median_wall(scenario, repeat: int) -> tuple[float, float]:
    walls, sim = [], 0.0
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = run(scenario)
        walls.append(time.perf_counter() - t0)
        sim = result.sim_time_s
    return statistics.median(walls), sim


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" / "vv01_lares.yaml"))
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--set", dest="overrides", action="append", default=[])
    args = p.parse_args()
    base = ["navigation=perfect", "simulation.end_time_s=350",
            "simulation.extend_past_injection=false", *args.overrides]
    with_gps = load_scenario(args.scenario, [*base, "gps.enabled=true"])
    without = load_scenario(args.scenario, [*base, "gps.enabled=false"])
    run(with_gps)  # warm up
    w_on, sim = _median_wall(with_gps, args.repeat)
    w_off, _ = _median_wall(without, args.repeat)
    print(f"VV01 ascent, {sim:.0f} s simulated, GPS at {with_gps.rates.gps_hz:g} Hz")
    print(f"wall time: with GPS {w_on:.2f} s, without {w_off:.2f} s (medians of {args.repeat})")
    print(f"difference: {1e3 * (w_on - w_off) / sim:.2f} ms per simulated second")
    prof = cProfile.Profile()
    prof.enable()
    run(with_gps)
    prof.disable()
    stats = pstats.Stats(prof)
    # the systems' entry points (the constellation is evaluated inside the receiver's update)
    cumulative = sum(ct for (path, _, name), (_, _, _, ct, _) in stats.stats.items()
                     if (path, name) in ENTRY_POINTS or
                     any(path.endswith(f) and name == n for f, n in ENTRY_POINTS))
    print(f"profile: the GPS systems' updates take {1e3 * cumulative / sim:.2f} ms per simulated "
          f"second (cumulative, cProfile inflates it)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
