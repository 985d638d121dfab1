"""Two sets of runs side by side, seed by seed: what a change did to the accuracy figures.

    python benchmarks/seed_compare.py BEFORE AFTER [--schemes none,loose,tight] [--seeds 1-5]

BEFORE and AFTER are folders of `lvnav run` results named ``<integration>_<seed>`` (each with
its summary.json), e.g. flown with

    for i in none loose tight; do for s in 1 2 3 4 5; do
      lvnav run scenarios/vv01_lares.yaml --seed $s --set integration=$i --quiet -o AFTER/${i}_$s
    done; done

For each scheme and seed: the navigation error at the 3rd stage's terminal point (position,
velocity), the time-averaged NEES of position and velocity over the powered flight, and the
final orbit's perigee and apogee altitudes and inclination, before and after. Reads only;
prints Markdown.
"""

import argparse
import json
import sys
from pathlib import Path


def _figures(summary: dict) -> dict:
    ne = summary.get("navigation_error", {})
    orbit = summary.get("final_orbit", {})
    return {
        "pos_m": ne.get("position_m"),
        "vel_mm_s": (None if ne.get("velocity_m_s") is None
                     else 1e3 * ne["velocity_m_s"]),
        "nees_p": ne.get("nees_position_mean"),
        "nees_v": ne.get("nees_velocity_mean"),
        "perigee_km": orbit.get("perigee_altitude_km"),
        "apogee_km": orbit.get("apogee_altitude_km"),
        "incl_deg": orbit.get("inclination_deg"),
    }


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-", 1)
        return list(range(int(a), int(b) + 1))
    return [int(x) for x in text.split(",")]


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.6g}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    p.add_argument("--schemes", default="none,loose,tight")
    p.add_argument("--seeds", default="1-5")
    args = p.parse_args()
    try:
        seeds = _seeds(args.seeds)
    except ValueError:
        print(f"seed_compare: --seeds {args.seeds!r}: write 1-5 or 1,2,3", file=sys.stderr)
        return 2
    keys = list(_figures({}))
    print("| scheme | seed | " + " | ".join(f"{k} before / after" for k in keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    missing = []
    for scheme in args.schemes.split(","):
        for seed in seeds:
            rows = []
            for folder in (args.before, args.after):
                path = folder / f"{scheme}_{seed}" / "summary.json"
                try:
                    rows.append(_figures(json.loads(path.read_text())))
                except (OSError, ValueError) as e:
                    missing.append(f"{path}: {e.__class__.__name__}")
                    rows.append(None)
            if None in rows:
                continue
            cells = [f"{_fmt(rows[0][k])} / {_fmt(rows[1][k])}" for k in keys]
            print(f"| {scheme} | {seed} | " + " | ".join(cells) + " |")
    for m in missing:
        print(f"missing: {m}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
