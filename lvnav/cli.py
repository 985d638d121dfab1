"""The ``lvnav`` command (DESIGN section 8).

    lvnav run SCENARIO [-o DIR] [--seed N] [--set dotted.field=value ...] [--no-figures]
    lvnav figures DIR
    lvnav diagram SCENARIO -o FILE [--seed N] [--set ...]
    lvnav montecarlo SCENARIO --runs N [-o DIR] [--workers K] [--figures] ...

Bad input (a scenario that does not load or validate, an override that names no field) gives one
message naming the file and the field on stderr and exit status 2, with no traceback and nothing
written.

``run`` checks that its results folder can be written before it simulates, writes its results
in a fresh folder (each file atomically, ``summary.json`` last), draws the figures there in a
child process from what it wrote (``logs.npz``), as ``lvnav figures DIR`` redraws them, and
then puts the files in place, replacing an earlier run's: figures that cannot be drawn leave the
results whole, and are reported as one line with exit status 1.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from lvnav import messages as msg
from lvnav.scenario import ScenarioError, load_scenario, seed_problem, to_yaml

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
EXIT_SIGINT = 128 + signal.SIGINT  # 130, as a shell reports a command Ctrl-C ended
EXIT_SIGTERM = 128 + signal.SIGTERM  # 143

LOGS_FILE = "logs.npz"
"""The arrays the figures of a run are drawn from (:func:`lvnav.simulation.figure_logs`)."""
CAMPAIGN_FIGURE = "campaign"
CONSISTENCY_FIGURE = "campaign_consistency"
_RUN_FIGURE = re.compile(r"^(flight|ascent|gps_visibility|navigation_error_\w+"
                         r"|navigation_velocity_error_\w+|satellites_used_\w+)\.(png|svg)$")
"""The names of the figures ``run`` draws (an earlier run's are removed when a new one's
results are put in place, so that the folder never shows figures of other results)."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lvnav", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def scenario_args(sp):
        sp.add_argument("scenario", help="scenario YAML file")
        sp.add_argument("--seed", type=int, default=None, help="replace the scenario's seed")
        sp.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="FIELD=VALUE",
                        help="override a scenario field (dotted path; repeatable)")

    run = sub.add_parser("run", help="simulate a scenario and write its results")
    scenario_args(run)
    run.add_argument("-o", "--output", default="out", help="results folder (default: out)")
    run.add_argument("--quiet", action="store_true", help="no progress or summary table")
    run.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                     help="draw the figures (PNG and SVG) after the results are written "
                          "(default: on)")

    fig = sub.add_parser("figures", help="draw the figures of a run's (or a campaign's) "
                                         "results folder")
    fig.add_argument("folder", help="a folder written by lvnav run or lvnav montecarlo")
    fig.add_argument("--quiet", action="store_true", help="no list of the files written")

    dia = sub.add_parser("diagram", help="export the diagram graph (DOT; SVG/PNG via Graphviz)")
    scenario_args(dia)
    dia.add_argument("-o", "--output", required=True,
                     help="output file: .dot, .svg or .png (the .dot is always written)")
    dia.add_argument("--max-depth", type=int, default=2,
                     help="levels of subdiagrams drawn open (default 2: the elements inside "
                          "the Truth, Sensors, Onboard and Analysis groups; 1: the groups)")

    mc = sub.add_parser("montecarlo", help="a campaign: the scenario run once per seed")
    mc.add_argument("scenario", help="scenario YAML file")
    mc.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="FIELD=VALUE",
                    help="override a scenario field (dotted path; repeatable)")
    mc.add_argument("--runs", type=int, required=True, help="number of runs (seeds)")
    mc.add_argument("--first-seed", type=int, default=None,
                    help="seeds first-seed .. first-seed + runs - 1 (default: the scenario's)")
    mc.add_argument("--workers", type=int, default=None,
                    help="local worker processes (default: the CPUs; 0: in this process)")
    mc.add_argument("--reducer", default=None, metavar="MODULE:FUNCTION",
                    help="reduce each run with this function (default: the run's summary)")
    mc.add_argument("-o", "--output", default="campaign",
                    help="campaign folder, resumed if it exists (default: campaign)")
    mc.add_argument("--quiet", action="store_true", help="no progress or summary table")
    mc.add_argument("--figures", action=argparse.BooleanOptionalAction, default=False,
                    help="draw the histograms of the runs' summaries (campaign.png|svg) "
                         "(default: off)")
    return p


def _fail(message: str, status: int) -> int:
    print(f"lvnav: error: {message}", file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "montecarlo":
        return _montecarlo(args)
    if args.command == "figures":
        return _figures(Path(args.folder), args.quiet)
    try:
        scenario = load_scenario(args.scenario, args.overrides, args.seed)
    except ScenarioError as e:
        return _fail(str(e), EXIT_BAD_INPUT)
    if args.command == "run":
        out = Path(args.output)
        try:
            staging, created = _staging_folder(out)
        except OutputError as e:
            return _fail(str(e), EXIT_BAD_INPUT)
        try:
            return _run(scenario, out, staging, args.quiet, args.figures, args.scenario)
        finally:
            _remove_staging(staging, created, out)
    return _diagram(scenario, Path(args.output), args.max_depth, args.scenario)


# -- run ---------------------------------------------------------------------------------------


def _print_summary(s: dict) -> None:
    print(f"scenario {s['scenario']}  seed {s['seed']}  plant {s['plant_mode']}  "
          f"navigation {s['navigation']}")
    print(f"{'event':26s} {'t (s)':>9s}")
    for e in s["events"]:
        print(f"{e['name']:26s} {e['t_s']:9.2f}")
    last = s.get("last_event")
    if last:
        print(f"state at {last['name']}: altitude {last['altitude_km']:.1f} km, "
              f"inertial speed {last['inertial_speed_m_s']:.1f} m/s, mass {last['mass_kg']:.0f} kg")
    print(f"max dynamic pressure {s['max_dynamic_pressure_kPa']:.1f} kPa")
    ex = s.get("flight_extremes", {})
    if "max_angle_of_attack_deg" in ex:
        print(f"max angle of attack (q > 5 kPa) {ex['max_angle_of_attack_deg']:.2f} deg; "
              f"longest at an actuator limit {ex.get('longest_at_actuator_limit_s', 0.0):.2f} s")
    ne = s.get("navigation_error")
    aiding = (s.get("gps_aiding") or {}).get("integration")
    if ne:
        x, y, z = ne["position_L_m"]
        source = ne["source"] if ne.get("scheme", "none") == "none" else (
            f"{ne['source']} + GPS, {ne['scheme']}")
        if aiding and aiding["aided_s"] <= 0.0:
            source = f"{ne['source']} alone: the {ne['scheme']} filter never had GPS"
        print(f"navigation error ({source}) at {ne['event']}: position {ne['position_m']:.1f}"
              f" m (X {x:.1f}, Y {y:.1f}, Z {z:.1f}), velocity {ne['velocity_m_s']:.2f} m/s, "
              f"radius {ne['radius_m']:.1f} m")
        if "position_sigma_m" in ne:
            print(f"  the filter's own 1-sigma: position {ne['position_sigma_m']:.1f} m, velocity "
                  f"{ne['velocity_sigma_m_s']:.3f} m/s; {ne['rejected_measurements']} "
                  f"measurements rejected by the gate")
    for key, label in (("integration", "integration filter"), ("receiver", "receiver's filter")):
        a = (s.get("gps_aiding") or {}).get(key)
        if a:
            print(f"GPS aiding ({label}, {a['filter']}): measurements accepted in "
                  f"{a['aided_s']:.0f} s of {a['span_s']:.0f} s "
                  f"({100.0 * a['aided_fraction']:.0f} % of the flight)")
    for key, alarms in (s.get("filter_health") or {}).items():
        for alarm in alarms:
            print(f"filter health ({key}): {alarm['kind']} alarm first raised at "
                  f"t = {alarm['t_s']:.1f} s")
    gps = s.get("gps")
    if gps and "error" in gps:
        e = gps["error"]
        print(f"GPS ({gps['solution']}) at {e['event']}: position {e['position_m']:.1f} m, "
              f"velocity {e['velocity_m_s']:.3f} m/s; during the ascent at least "
              f"{gps['min_satellites_ascent']} satellites, PDOP at most "
              f"{gps['max_pdop_ascent']:.1f}")
    orbit = s.get("final_orbit")
    if orbit:
        print(f"final orbit {orbit['perigee_altitude_km']:.2f} x {orbit['apogee_altitude_km']:.2f}"
              f" km, inclination {orbit['inclination_deg']:.4f} deg, RAAN {orbit['raan_deg']:.3f}"
              f" deg, argument of latitude {orbit['argument_of_latitude_deg']:.3f} deg")
    print(f"simulated {s['sim_time_s']:.0f} s in {s['wall_time_s']:.1f} s "
          f"({s['real_time_factor']:.0f} x real time)")


def summary_warnings(s: dict) -> list[str]:
    """What a run's summary warns about: a filter that had GPS measurements for too little of
    the flight (``gps_aiding``), and each health alarm a filter raised (``filter_health``)."""
    out = [a["warning"] for a in (s.get("gps_aiding") or {}).values() if a.get("warning")]
    for key, alarms in (s.get("filter_health") or {}).items():
        out += [f"the {key} filter raised its {a['kind']} alarm at t = {a['t_s']:.1f} s"
                for a in alarms]
    return out


class OutputError(ValueError):
    """A results folder that cannot be written: one line naming it."""


def _staging_folder(out: Path) -> tuple[Path, Path | None]:
    """A fresh folder that the run writes into, made before anything is simulated so that an
    output that cannot be written (``-o`` under a file, a read-only folder, a name too long)
    is reported at once; :func:`_publish` puts its files in ``out``. It is inside ``out`` when
    that exists, else beside it. Returns (the folder, the first of ``out``'s parent folders
    that this made, or None), for :func:`_remove_staging`.

    Raises:
        OutputError: naming ``out`` and the problem.
    """
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: the output must be a folder, and this is a file")
    above = next((p for p in out.absolute().parents if p.exists() and not p.is_dir()), None)
    if above is not None:
        raise OutputError(f"{out}: cannot write the results there: {above} is a file")
    created = next((p for p in reversed(out.absolute().parents) if not p.exists()), None)
    try:
        if out.is_dir():
            if not os.access(out, os.W_OK | os.X_OK):
                raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
            return Path(tempfile.mkdtemp(prefix=".lvnav-run-", dir=out)), None
        out.parent.mkdir(parents=True, exist_ok=True)
        out.mkdir()  # the name itself must be one that the parent folder can hold
        out.rmdir()
        staging = tempfile.mkdtemp(prefix=f".{out.name[:40]}.lvnav-run-", dir=out.parent)
        return Path(staging), created
    except OSError as e:
        _remove_created(created)
        raise OutputError(f"{out}: cannot write the results there: {e.strerror or e}") from None


def _remove_created(created: Path | None) -> None:
    """Remove the parent folders that :func:`_staging_folder` made, if they hold nothing."""
    if created is not None and created.is_dir() and not any(
            p.is_file() for p in created.rglob("*")):
        shutil.rmtree(created, ignore_errors=True)


def _remove_staging(staging: Path, created: Path | None, out: Path) -> None:
    """Remove what a run that did not publish (bad input, a failure, an interrupt) left."""
    shutil.rmtree(staging, ignore_errors=True)
    if not out.exists():
        _remove_created(created)


_RUN_FILES = frozenset({"summary.json", "timeseries.nc", "navigation_error.nc", "scenario.yaml",
                        LOGS_FILE})
"""The results ``run`` writes besides its figures (:data:`_RUN_FIGURE`)."""


def _is_run_file(name: str) -> bool:
    return name in _RUN_FILES or bool(_RUN_FIGURE.match(name))


def _publish(staging: Path, out: Path) -> None:
    """Put the run written in ``staging`` in place as ``out``: renamed whole when ``out`` does
    not exist; else the files of the earlier run in ``out`` are removed (its summary first, so
    that no moment shows a summary beside other results) and the new ones moved in (the
    summary last), leaving any file not of a run untouched, and never two runs mixed."""
    if not out.exists():
        staging.rename(out)
        return
    old = sorted((p for p in out.iterdir() if p.is_file() and _is_run_file(p.name)),
                 key=lambda p: p.name != "summary.json")
    for path in old:
        path.unlink()
    new = sorted(staging.iterdir(), key=lambda p: p.name == "summary.json")
    for path in new:
        os.replace(path, out / path.name)


def _run(scenario, out: Path, staging: Path, quiet: bool, figures: bool = True,
         source: str = "<scenario>") -> int:
    """Build and fly ``scenario``, write its results and figures in ``staging``, then move
    them into ``out``. A scenario whose data files the build rejects is bad input (exit 2,
    nothing written)."""
    from lvnav.diagram import build_diagram
    from lvnav.simulation import simulate, summary

    def progress(t, end):
        if not quiet:
            print(f"  t = {t:8.1f} s of {end:.0f} s", file=sys.stderr, flush=True)

    try:
        built = build_diagram(scenario)
    except ScenarioError as e:
        return _fail(str(ScenarioError(source, e.field_path, e.problem)), EXIT_BAD_INPUT)
    result = simulate(built, progress=progress)
    s = summary(result)
    _write_results(result, s, staging)
    if not quiet:
        _print_summary(s)
    for warning in summary_warnings(s):
        print(f"lvnav: warning: {warning}", file=sys.stderr)
    status = 0
    if figures:
        if not quiet:
            print("drawing the figures ...", file=sys.stderr, flush=True)
        drawn, problem = figures_in_child(staging)
        if problem is not None:
            status = _fail(f"{out}: the figures could not be drawn: {problem} (the results "
                           "are complete)", EXIT_FAILED)
        elif not quiet:
            print(f"figures: {len(drawn)} files (PNG and SVG)")
    _publish(staging, out)
    if not quiet:
        print(f"results in {out}/")
    return status


def _write_results(result, s: dict, out: Path) -> None:
    """The results of a run in the fresh folder ``out``, each file atomically, the summary
    last (its presence means the run completed)."""
    import numpy as np

    from lvnav.results import atomic_path, write_json, write_text, write_timeseries
    from lvnav.simulation import figure_logs

    scenario = result.scenario
    attrs = {"scenario": scenario.name, "seed": str(scenario.seed),
             "frames": "I: Earth-centred inertial; B: body (X to the nose); see lvnav docs",
             "source": "lvnav run"}
    write_timeseries(out / "timeseries.nc", result.t_s,
                     {"truth": (msg.TRUTH_STATE, result.truth),
                      "flight": (msg.FLIGHT_QUANTITIES, result.flight)}, attrs)
    if result.navigation_error is not None and len(result.navigation_error):
        ne = result.navigation_error
        write_timeseries(out / "navigation_error.nc", ne[:, msg.NAVIGATION_ERROR.index("t")],
                         {"navigation_error": (msg.NAVIGATION_ERROR, ne)},
                         {**attrs, "frames": "L: launch frame (INCS), inertial"})
    write_text(out / "scenario.yaml", to_yaml(scenario))
    with atomic_path(out / LOGS_FILE) as tmp, open(tmp, "wb") as f:
        np.savez(f, **figure_logs(result))
    write_json(out / "summary.json", s)  # last: its presence means the run completed


# -- figures -----------------------------------------------------------------------------------


class NoResults(ValueError):
    """A folder with neither a run's ``logs.npz`` nor a campaign's run records."""


def draw_figures(folder: str | Path) -> list[Path]:
    """Draw the figures of a results folder, each written atomically as PNG and SVG: a run's
    (``lvnav run``: from its ``logs.npz``) or a campaign's (``lvnav montecarlo``: the
    histograms of its runs' summaries). Returns the files written.

    Raises:
        NoResults: the folder holds neither.
    """
    folder = Path(folder)
    logs_path = folder / LOGS_FILE
    if logs_path.is_file():
        import numpy as np

        from lvnav.analysis.plots import run_figures, save_figure

        with np.load(logs_path, allow_pickle=False) as f:
            logs = {name: f[name] for name in f.files}
        written = []
        for stem, fig in run_figures(logs):
            written += save_figure(fig, folder / stem)
        return written
    from lvnav import montecarlo as mc

    if (folder / mc.RUNS_FOLDER).is_dir() or (folder / mc.CAMPAIGN_FILE).is_file():
        return _campaign_figures(folder)
    raise NoResults(f"{folder}: no results to draw (neither a run's {LOGS_FILE} nor a "
                    f"campaign's {mc.RUNS_FOLDER}/)")


def _campaign_figures(folder: Path) -> list[Path]:
    """The histograms of the default summary fields over a campaign's finished runs (the
    fields no run has are left out) and, when its runs kept NEES or NIS series, the ensemble
    consistency against time (:func:`lvnav.analysis.plots.consistency_figure`); none: no
    figure."""
    import yaml

    from lvnav import montecarlo as mc
    from lvnav.analysis.plots import campaign_figure, consistency_figure, save_figure

    campaign = mc.load_campaign(folder)
    values = {}
    for name, field in mc.DEFAULT_FIELDS.items():
        v = []
        for record in campaign.results:
            try:
                x = field(record["summary"])
            except (KeyError, IndexError, TypeError):
                continue
            if x is not None:
                v.append(float(x))
        if v:
            values[name] = v
    title = folder.name
    scenario_file = folder / mc.SCENARIO_FILE
    if scenario_file.is_file():
        title = yaml.safe_load(scenario_file.read_text(encoding="utf-8")).get("name") or title
    written = []
    if values:
        written += save_figure(campaign_figure(values, f"{title}, {len(campaign.results)} runs"),
                               folder / CAMPAIGN_FIGURE)
    tests = mc.ensemble_tests(campaign.results)
    if tests:
        written += save_figure(consistency_figure(tests, title), folder / CONSISTENCY_FIGURE)
    return written


def _figure_task(folder: str) -> dict:
    """:func:`draw_figures` as the child process runs it: ``{"written": [files], "problem":
    None}``, or no files and the problem in one line; it never raises."""
    try:
        return {"written": [str(p) for p in draw_figures(folder)], "problem": None}
    except Exception as e:  # any failure of the figures, reported by the parent in one line
        return {"written": [], "problem": f"{type(e).__name__}: {e}".splitlines()[0]}


_CHILD = ("import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
          "from lvnav.cli import _figure_task; print(json.dumps(_figure_task(sys.argv[2])))")
"""The child's program: the parent's import path (so the same lvnav draws), then the task."""


def figures_in_child(folder: Path) -> tuple[list[str], str | None]:
    """Draw the figures of ``folder`` in a fresh interpreter with this one's import path, so
    that a figure that fails or crashes cannot touch the results written before. Unlike the
    ``spawn`` start method it does not import the caller's ``__main__`` again. Returns (files
    written, None) or ([], the problem in one line); what the child wrote on stderr
    (warnings) is passed on."""
    done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(sys.path), str(folder)],
                          capture_output=True, text=True)
    try:
        answer = json.loads(done.stdout.strip().splitlines()[-1])
        written, problem = list(answer["written"]), answer["problem"]
    except (IndexError, ValueError, KeyError, TypeError):
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        if done.returncode < 0:
            return [], f"the figure process was killed by signal {-done.returncode}"
        return [], (f"the figure process exited with status {done.returncode}"
                    + (f": {lines[-1].strip()}" if lines else ""))
    if done.stderr:
        sys.stderr.write(done.stderr)
    return written, problem


def _figures(folder: Path, quiet: bool) -> int:
    if not folder.is_dir():
        return _fail(f"{folder}: no such results folder", EXIT_BAD_INPUT)
    try:
        written = draw_figures(folder)
    except NoResults as e:
        return _fail(str(e), EXIT_BAD_INPUT)
    except Exception as e:  # one line, no traceback: the results themselves are untouched
        return _fail(f"{folder}: the figures could not be drawn: {type(e).__name__}: {e}"
                     .splitlines()[0], EXIT_FAILED)
    if not quiet:
        print(f"wrote {len(written)} files in {folder}/")
    return 0


# -- diagram -----------------------------------------------------------------------------------


def graphviz_string(built, max_depth: int = 2) -> str:
    """The diagram's Graphviz DOT text with Drake's per-process system ids renumbered in order
    of appearance, so the same scenario always gives the same text. ``max_depth`` 2 draws the
    elements inside the Truth, Sensors, Onboard and Analysis subdiagrams."""
    dot = built.diagram.GetGraphvizString(max_depth=max_depth, options={"path/split": "I/O"})
    ids: dict[str, str] = {}

    def renumber(m: re.Match) -> str:
        key = m.group(0)
        if key not in ids:
            ids[key] = str(len(ids) + 1)
        return ids[key]

    # system ids appear as s<N>, s<N>in and s<N>out (a subdiagram's exported ports),
    # cluster<N>..., clusters<N>in / out, and digraph _<N>
    dot = re.sub(r"(?<=\bs)\d+(?=\b|in\b|out\b)|(?<=clusters)\d+(?=in\b|out\b)"
                 r"|(?<=cluster)\d+|(?<=digraph _)\d+", renumber, dot)
    # Drake emits the edges in an order that varies between builds: sort each run of edges
    lines, edges, out = dot.splitlines(), [], []
    for line in lines + [""]:
        if " -> " in line:
            edges.append(line)
            continue
        out.extend(sorted(edges))
        edges = []
        out.append(line)
    return "\n".join(out[:-1]) + ("\n" if dot.endswith("\n") else "")


def _diagram(scenario, out: Path, max_depth: int, source: str = "<scenario>") -> int:
    from lvnav.diagram import build_diagram
    from lvnav.results import atomic_path, write_text

    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("dot", "svg", "png"):
        return _fail(f"{out}: the output must end in .dot, .svg or .png", EXIT_BAD_INPUT)
    try:
        built = build_diagram(scenario)
    except ScenarioError as e:
        return _fail(str(ScenarioError(source, e.field_path, e.problem)), EXIT_BAD_INPUT)
    dot = graphviz_string(built, max_depth)
    dot_path = out.with_suffix(".dot")
    write_text(dot_path, dot)
    if fmt == "dot":
        print(f"wrote {dot_path}")
        return 0
    exe = shutil.which("dot")
    if exe is None:
        return _fail(f"wrote {dot_path}, but Graphviz's 'dot' is not on the PATH to render {out}"
                     " (Debian package graphviz)", EXIT_FAILED)
    try:
        with atomic_path(out) as tmp:
            done = subprocess.run([exe, f"-T{fmt}", "-o", str(tmp), str(dot_path)],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                raise RuntimeError(done.stderr.strip())
    except RuntimeError as e:
        return _fail(f"Graphviz could not render {out}: {e}", EXIT_FAILED)
    print(f"wrote {dot_path} and {out}")
    return 0


# -- montecarlo --------------------------------------------------------------------------------


def _seed_list(seeds: list[int]) -> str:
    return ", ".join(map(str, seeds[:10])) + (" ..." if len(seeds) > 10 else "")


def _print_consistency(c: dict | None) -> None:
    """The campaign's ensemble consistency (``campaign.json``'s ``consistency``) as a table:
    per quantity the fraction of the instants whose average over the runs is inside, below and
    above its 95 % bounds, then the runs whose own NEES check flags them."""
    if not c or "runs" not in c:
        return
    print(f"consistency over {c['runs']} runs: the average over the runs at each instant "
          f"against its {100 * c['probability']:.0f} % chi-square bounds")
    print(f"{'quantity':30s} {'instants':>9s} {'inside':>8s} {'below':>8s} {'above':>8s}")
    for key in ("nees_position", "nees_velocity", "nis"):
        if key in c:
            q = c[key]
            print(f"{key:30s} {q['instants']:9d} {100 * q['inside']:7.1f}% "
                  f"{100 * q['below']:7.1f}% {100 * q['above']:7.1f}%")
    flagged = [f"{quantity} {flag}: seeds {_seed_list(seeds)}"
               for quantity, flags in c["runs_flagged"].items()
               for flag, seeds in flags.items()]
    print(f"runs whose own NEES leaves its bounds: {'; '.join(flagged) or 'none'}")


class Terminated(BaseException):
    """SIGTERM, raised in the main thread as Python raises KeyboardInterrupt for SIGINT."""


def _raise_terminated(signum, frame):
    raise Terminated


@contextlib.contextmanager
def _sigterm_raises():
    """SIGTERM raises :class:`Terminated` in the block (a campaign then ends as on Ctrl-C)."""
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _interrupted(folder: Path, how: str, status: int) -> int:
    """One line for a campaign that Ctrl-C or SIGTERM ended (its workers already killed)."""
    from lvnav import montecarlo as mc

    done = len(mc.seeds_on_disk(folder))
    return _fail(f"{folder}: campaign interrupted ({how}); {done} finished run(s) kept in "
                 f"{folder}/{mc.RUNS_FOLDER}/: run the same command again to resume", status)


def _montecarlo(args) -> int:
    """``lvnav montecarlo``; Ctrl-C (SIGINT) or SIGTERM ends it within a second or so: the
    workers killed, the finished runs kept, one line and status 130 (143 for SIGTERM)."""
    try:
        with _sigterm_raises():
            return _campaign(args)
    except KeyboardInterrupt:
        return _interrupted(Path(args.output), "SIGINT", EXIT_SIGINT)
    except Terminated:
        return _interrupted(Path(args.output), "SIGTERM", EXIT_SIGTERM)


def _campaign(args) -> int:
    from lvnav import montecarlo as mc

    try:
        scenario = load_scenario(args.scenario, args.overrides)
    except ScenarioError as e:
        return _fail(str(e), EXIT_BAD_INPUT)
    first = scenario.seed if args.first_seed is None else args.first_seed
    if args.runs < 1:
        return _fail(f"--runs must be 1 or more, not {args.runs}", EXIT_BAD_INPUT)
    named = f"--first-seed {first}" if args.first_seed is not None else args.scenario
    for seed in (first, first + args.runs - 1):  # each seed of the campaign, as run --seed
        problem = seed_problem(seed)
        if problem:
            return _fail(f"{named}: seed: {problem} (the campaign's seeds are {first} .. "
                         f"{first + args.runs - 1})", EXIT_BAD_INPUT)
    if args.workers is not None and args.workers < 0:
        return _fail(f"--workers must be 0 or more, not {args.workers}", EXIT_BAD_INPUT)
    seeds = range(first, first + args.runs)

    def progress(done, total):
        if not args.quiet:
            print(f"runs done: {done} / {total}", file=sys.stderr, flush=True)

    try:
        reducer = mc.resolve_reducer(args.reducer)
        result = mc.run_campaign(scenario, seeds, args.output, workers=args.workers,
                                 reducer=reducer, progress=progress)
    except mc.CampaignError as e:
        return _fail(str(e), EXIT_BAD_INPUT)
    except OSError as e:  # a full disk, say: the workers are already stopped
        return _fail(f"{e.filename or args.output}: {e.strerror or e}; "
                     f"{len(mc.seeds_on_disk(args.output))} finished run(s) kept in "
                     f"{args.output}/{mc.RUNS_FOLDER}/: run the same command again to resume",
                     EXIT_FAILED)
    if not args.quiet:
        walls = [r["wall_time_s"] for r in result.results + result.failures]
        median = f"{mc.percentiles(walls, (50,))[0]:.2f} s" if walls else "-"
        print(f"campaign {scenario.name}  seeds {first} .. {first + args.runs - 1}  "
              f"in {result.folder}/")
        print(f"{'runs':>6s} {'done':>6s} {'failed':>6s} {'ran now':>8s} {'wall (s)':>9s} "
              f"{'median run':>11s}")
        print(f"{len(result.seeds):6d} {len(result.results):6d} {len(result.failed):6d} "
              f"{len(result.ran):8d} {result.wall_time_s:9.1f} {median:>11s}")
        every = mc.aggregate(result.results, mc.DEFAULT_FIELDS)
        stats = {k: v for k, v in every.items() if v["n"]}
        if stats:
            print(f"{'field':30s} {'median':>12s} {'p05':>12s} {'p95':>12s}")
            for name, st in stats.items():
                print(f"{name:30s} {st['median']:12.4g} {st['p05']:12.4g} {st['p95']:12.4g}")
        _print_consistency(mc.consistency(every, result.results))
    problems = []
    if args.figures and result.results:
        drawn, problem = figures_in_child(Path(result.folder))
        if problem is not None:
            problems.append(f"the figures could not be drawn: {problem}")
        elif not args.quiet:
            print(f"figures: {', '.join(Path(p).name for p in drawn) or 'none'}")
    if result.failed:
        problems.append(f"{len(result.failed)} run(s) failed (seeds {_seed_list(result.failed)};"
                        f" see {result.folder}/{mc.RUNS_FOLDER}/seed_*.failed.json)")
    if result.missing:
        problems.append(f"{len(result.missing)} run(s) did not finish (seeds "
                        f"{_seed_list(result.missing)}; run the same command again to resume)")
    if problems:
        return _fail("; ".join(problems), EXIT_FAILED)
    return 0


if __name__ == "__main__":
    sys.exit(main())
