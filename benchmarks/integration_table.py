"""The integration schemes side by side, from campaign folders of `lvnav montecarlo`.

    lvnav montecarlo scenarios/vv01_lares.yaml --runs 50 --first-seed 1 \\
        --set integration=tight --set simulation.end_time_s=350 \\
        --set simulation.extend_past_injection=false -o runs/tight      # ascent only
    lvnav montecarlo scenarios/vv01_lares.yaml --runs 50 --first-seed 1 \\
        --set integration=tight -o runs/inj_tight                        # to the orbit
    python benchmarks/integration_table.py runs/none runs/loose runs/tight ...

For each folder (one scheme): the position and velocity error at the 3rd stage's terminal point
(median and 95th percentile), the NEES averaged over the runs (time-averaged from lift-off to the
terminal point) with its two-sided 95 % chi-square bounds, the NIS per dof, the real-time factor
of one run (median of simulated over wall time: the runs share the machine's cores, so it is the
factor of one run per core), and, for campaigns flown to the orbit, the spread of the orbit's
perigee, apogee and inclination errors against the scenario's target (mean, standard deviation,
5th and 95th percentiles). With an INS-only folder among them, also each scheme's INS-only over
integrated position error at the terminal point, seed by seed (smallest and median: the issue's
"at least 50 times better"). Reads only; prints Markdown.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lvnav.montecarlo import campaign_summary, load_campaign  # noqa: E402
from lvnav.scenario import load_scenario  # noqa: E402


def _fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def _scheme(folder: Path) -> tuple[str, object]:
    scenario = load_scenario(folder / "scenario.yaml")
    name = scenario.integration if scenario.integration != "none" else "INS only"
    return f"{name} ({scenario.navigation})", scenario


def accuracy_row(folder: Path) -> str:
    name, _ = _scheme(folder)
    result = load_campaign(folder)
    summary = campaign_summary(result)
    st, cons = summary["statistics"], summary["consistency"] or {}
    p, v = st["navigation_position_error_m"], st["navigation_velocity_error_m_s"]
    rtf = [r["summary"]["real_time_factor"] for r in result.results]

    def nees(key):
        c = cons.get(key)
        if not c:
            return "-"
        lo, hi = c["bounds_95"]
        return f"{c['anees']:.2f} [{lo:.2f}, {hi:.2f}]{'' if c['inside'] else ' out'}"

    nis = cons.get("nis")
    nis_text = "-" if not nis else f"{nis['per_dof']:.2f} [{nis['bounds_95'][0]:.3f}, " \
                                   f"{nis['bounds_95'][1]:.3f}]"
    return (f"| {name} | {p['n']} | {_fmt(p['median'])} | {_fmt(p['p95'])} | "
            f"{_fmt(v['median'])} | {_fmt(v['p95'])} | {nees('position')} | "
            f"{nees('velocity')} | {nis_text} | {np.median(rtf):.0f} |")


def injection_row(folder: Path) -> str | None:
    name, scenario = _scheme(folder)
    if not scenario.simulation.extend_past_injection:
        return None  # an ascent-only campaign: its orbit is the 3rd stage's transfer orbit
    orbits = [r["summary"].get("final_orbit") for r in load_campaign(folder).results]
    orbits = [o for o in orbits if o]
    if not orbits:
        return None
    t = scenario.target_orbit
    cells = []
    for key, target in (("perigee_altitude_km", t.perigee_altitude_km),
                        ("apogee_altitude_km", t.apogee_altitude_km),
                        ("inclination_deg", t.inclination_deg)):
        e = np.array([o[key] - target for o in orbits])
        p5, p95 = np.percentile(e, [5, 95])
        cells.append(f"{e.mean():.3g} / {e.std(ddof=1):.3g} / [{p5:.3g}, {p95:.3g}]")
    return f"| {name} | {len(orbits)} | " + " | ".join(cells) + " |"


def _position_errors(folder: Path) -> dict[int, float]:
    out = {}
    for r in load_campaign(folder).results:
        ne = r["summary"].get("navigation_error")
        if ne:
            out[int(r["seed"])] = float(ne["position_m"])
    return out


def ratio_rows(folders: list[Path]) -> list[str]:
    """INS-only over scheme position error, same seed: smallest and median, per scheme."""
    ins = [f for f in folders if load_scenario(f / "scenario.yaml").integration == "none"]
    if not ins:
        return []
    free = _position_errors(ins[0])
    rows = []
    for folder in folders:
        if folder == ins[0]:
            continue
        errors = _position_errors(folder)
        r = [free[k] / e for k, e in errors.items() if k in free and e > 0.0]
        if r:
            rows.append(f"| {_scheme(folder)[0]} | {len(r)} | {min(r):.0f} | "
                        f"{np.median(r):.0f} |")
    return rows


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", type=Path)
    args = p.parse_args()
    print("| scheme | runs | position m, median | p95 | velocity m/s, median | p95 | "
          "NEES position [95 %] | NEES velocity [95 %] | NIS per dof [95 %] | RTF |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for folder in args.folders:
        print(accuracy_row(folder))
    rows = [r for r in (injection_row(f) for f in args.folders) if r]
    if rows:
        print()
        print("| scheme | runs | perigee error km: mean / std / [p5, p95] | apogee error km | "
              "inclination error deg |")
        print("|---|---|---|---|---|")
        print("\n".join(rows))
    ratios = ratio_rows(args.folders)
    if ratios:
        print()
        print("| scheme | seeds | INS-only / integrated position error: smallest | median |")
        print("|---|---|---|---|")
        print("\n".join(ratios))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
