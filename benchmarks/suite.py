"""The benchmark suite, to compare two commits of lvnav: whole-process timings of its flights, a
campaign, the import and the diagram build (issue 16).

    python benchmarks/suite.py run -o bench.json [--repeat 5] [--repeat-long 1]
                                   [--only a,b,...] [--tree PATH] [--python EXE]
    python benchmarks/suite.py run -o bench.json --profile CASE [--tree PATH]
    python benchmarks/suite.py compare old.json new.json

Each case is one command run as a child process of its own: its CPU time is the user + system
time of that process and of the processes it waited for (a campaign's workers), as ``os.wait4``
reports it, and its wall time is measured around it. A case runs ``--repeat`` times (default 5;
the long cases, the flight to orbit and the campaign, ``--repeat-long`` times, default 1) and
the JSON keeps the median, min and max and every repeat (the machine is noisy: quote medians and
ratios). The cases:

    import              python -c "import lvnav"
    import_build        a child that imports lvnav's scenario and diagram modules, loads the
                        reference scenario (integration=tight, seed 1) and builds its diagram,
                        timing the import, the loading and the build itself (perf_counter and
                        process_time) and printing them as JSON
    ins_525             lvnav run, VV01 seed 1, integration=none, 525 s, no extension
    tight_525           the same with integration=tight
    figures             tight_525 with its figures drawn: only when the tree's ``lvnav run`` has
                        a figure switch (--no-figures / --figures); the flights above then run
                        without figures and the JSON says which form was used
    reference_orbit     lvnav run, VV01 seed 1, the scenario's own integration and end (long)
    campaign_tight_20   lvnav montecarlo, 20 runs from seed 1, 2 workers, tight, 525 s (long):
                        the wall time is the campaign's figure

The tree measured (``--tree``, default the repository this file is in) runs with
``PYTHONPATH=<tree>`` and its folder as the working directory, so one copy of the suite measures
any checkout; the JSON records its commit (and whether tracked files differ from it), the Python
and Drake versions, the machine and the date, and is written atomically after every case.
``--profile CASE`` times nothing: it runs CASE once under cProfile (a campaign with
``--workers 0``, so that its runs are in the profiled process), prints the 25 functions with the
most own time and writes ``<json stem>.<CASE>.pstats`` next to the JSON path given by ``-o``.

``compare`` prints, per case, the old and new medians of CPU and wall time and their ratio
old / new (above 1: the new commit is faster), and flags a case missing from, or failed in, one
file. Bad input (a missing file, a JSON that is not a suite result, an unknown case) gives one
error line naming the file or field and exit status 2.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import pstats
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SUITE = "lvnav benchmark suite"
SCHEMA = 1
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
SCENARIO = "scenarios/vv01_lares.yaml"
TOP_FUNCTIONS = 25

_SHORT = ["--set", "simulation.end_time_s=525", "--set", "simulation.extend_past_injection=false"]

BUILD_PROBE = """\
import json, time
w0, c0 = time.perf_counter(), time.process_time()
import lvnav, lvnav.diagram, lvnav.scenario
w1, c1 = time.perf_counter(), time.process_time()
scenario = lvnav.scenario.load_scenario(SCENARIO, ["integration=tight"], 1)
w2, c2 = time.perf_counter(), time.process_time()
lvnav.diagram.build_diagram(scenario)
w3, c3 = time.perf_counter(), time.process_time()
print(json.dumps({"import_wall_s": w1 - w0, "import_cpu_s": c1 - c0,
                  "scenario_wall_s": w2 - w1, "scenario_cpu_s": c2 - c1,
                  "build_wall_s": w3 - w2, "build_cpu_s": c3 - c2}))
""".replace("SCENARIO", repr(SCENARIO))

PREFLIGHT = """\
import importlib.metadata, json, platform, lvnav
print(json.dumps({"lvnav": lvnav.__file__, "python": platform.python_version(),
                  "drake": importlib.metadata.version("drake")}))
"""


@dataclass(frozen=True)
class Case:
    """One benchmark: ``kind`` is "flight" (``lvnav run``, whose summary.json gives the simulated
    time), "campaign" (``lvnav montecarlo``: the runs' simulated times summed) or "probe" (a
    Python snippet; ``reports`` when it prints its own timings as JSON)."""

    name: str
    kind: str
    args: tuple[str, ...] = ()
    code: str = ""
    long: bool = False
    figures: bool = False  # the flight draws its figures (the case exists only with a switch)
    reports: bool = False


CASES = {c.name: c for c in (
    Case("import", "probe", code="import lvnav"),
    Case("import_build", "probe", code=BUILD_PROBE, reports=True),
    Case("ins_525", "flight", ("--seed", "1", "--set", "integration=none", *_SHORT)),
    Case("tight_525", "flight", ("--seed", "1", "--set", "integration=tight", *_SHORT)),
    Case("figures", "flight", ("--seed", "1", "--set", "integration=tight", *_SHORT),
         figures=True),
    Case("reference_orbit", "flight", ("--seed", "1"), long=True),
    Case("campaign_tight_20", "campaign",
         ("--runs", "20", "--first-seed", "1", "--workers", "2", "--set", "integration=tight",
          *_SHORT), long=True),
)}
PHASES = ("import", "scenario", "build")  # what import_build reports, each in wall and CPU


class BadInput(Exception):
    """Input the suite refuses: its message names the file, field or option."""


# -- measuring ---------------------------------------------------------------------------------


def time_child(argv: list[str], cwd: Path, env: dict, log_dir: Path) -> dict:
    """Run ``argv`` to its end; its exit status, wall time and the CPU time (user and system) of
    the process and of every process it waited for, from ``os.wait4``. stdout and stderr go to
    files in ``log_dir`` (their text is returned)."""
    out_path, err_path = log_dir / "stdout.txt", log_dir / "stderr.txt"
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=out,
                                stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait
    return {"returncode": proc.returncode, "wall_s": wall, "user_s": usage.ru_utime,
            "sys_s": usage.ru_stime, "cpu_s": usage.ru_utime + usage.ru_stime,
            "max_rss_mb": usage.ru_maxrss / 1024.0,  # Linux: kilobytes
            "stdout": out_path.read_text(errors="replace"),
            "stderr": err_path.read_text(errors="replace")}


def stats(values: list[float]) -> dict:
    """Median, min, max and the values themselves."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "runs": list(values)}


def _command(case: Case, python: str, out: str, figure_args: list[str]) -> list[str]:
    """The child's command line, writing its results under ``out``."""
    if case.kind == "probe":
        return [python, "-c", case.code]
    if case.kind == "flight":
        return [python, "-m", "lvnav.cli", "run", SCENARIO, *case.args, *figure_args, "--quiet",
                "-o", out]
    return [python, "-m", "lvnav.cli", "montecarlo", SCENARIO, *case.args, "--quiet", "-o", out]


def _sim_time_s(case: Case, out: Path) -> tuple[float | None, int | None]:
    """The simulated time of the child's results (a campaign's runs summed) and the number of
    runs, or None when the case has no results."""
    if case.kind == "flight":
        return float(json.loads((out / "summary.json").read_text())["sim_time_s"]), 1
    if case.kind == "campaign":
        runs = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("seed_*.json"))
                if not p.name.endswith(".failed.json")]
        return sum(float(r["summary"]["sim_time_s"]) for r in runs), len(runs)
    return None, None


def _last_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


def measure(case: Case, repeats: int, tree: Path, python: str, figure_args: list[str]) -> dict:
    """``repeats`` runs of ``case`` in fresh temporary folders; the case's entry of the JSON."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    samples, sims, phases, runs = [], [], [], None
    command = None
    for _ in range(repeats):
        tmp = Path(tempfile.mkdtemp(prefix=f"lvnav-bench-{case.name}-"))
        try:
            out = tmp / "out"
            argv = _command(case, python, str(out), figure_args)
            command = _command(case, "python", "TMP", figure_args)
            t = time_child(argv, tree, env, tmp)
            if t["returncode"] != 0:
                return {"command": command, "error": f"exit status {t['returncode']}: "
                        f"{_last_line(t['stderr']) or '(no message)'}"}
            try:
                sim, runs = _sim_time_s(case, out)
                if case.reports:
                    phases.append(json.loads(_last_line(t["stdout"])))
            except (OSError, KeyError, TypeError, ValueError) as e:
                return {"command": command, "error": f"its results do not read: {e!r}"}
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        samples.append(t)
        sims.append(sim)
    entry = {"command": command, "repeats": repeats, "long": case.long}
    for key in ("cpu_s", "wall_s", "user_s", "sys_s", "max_rss_mb"):
        entry[key] = stats([s[key] for s in samples])
    if sims[0] is not None:
        entry["sim_time_s"] = sims[0]
        if len(set(sims)) > 1:
            entry["sim_time_s_runs"] = sims  # should never differ: a run is fixed by its seed
        entry["real_time_factor_cpu"] = sims[0] / entry["cpu_s"]["median"]
        entry["real_time_factor_wall"] = sims[0] / entry["wall_s"]["median"]
    if case.kind == "campaign":
        entry["runs"] = runs
    if phases:
        entry["phases"] = {k: stats([p[k] for p in phases]) for k in phases[0]}
    return entry


# -- the tree measured -------------------------------------------------------------------------


def figure_switch(run_help: str) -> dict | None:
    """The arguments that turn an ``lvnav run`` flight's figures off and on, read from its
    ``--help`` text, or None when it has no such switch (every flight draws them)."""
    def has(flag):
        return re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", run_help) is not None

    if has("--no-figures"):
        return {"off": ["--no-figures"], "on": ["--figures"] if has("--figures") else []}
    if has("--figures"):
        return {"off": [], "on": ["--figures"]}
    return None


def _git(tree: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(tree), *args], capture_output=True, text=True)
    except OSError:
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def describe_tree(tree: Path, python: str) -> dict:
    """What the JSON records about the tree and the interpreter; checks that the tree's lvnav
    is the one imported."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    try:
        done = subprocess.run([python, "-c", PREFLIGHT], cwd=tree, env=env, capture_output=True,
                              text=True)
    except OSError as e:
        raise BadInput(f"--python {python}: does not run ({e.strerror or e})") from None
    if done.returncode != 0:
        raise BadInput(f"{tree}: lvnav does not import there ({_last_line(done.stderr)})")
    info = json.loads(_last_line(done.stdout))
    if not Path(info["lvnav"]).resolve().is_relative_to(tree):
        raise BadInput(f"{tree}: lvnav imports from {info['lvnav']}, not from this tree")
    run_help = subprocess.run([python, "-m", "lvnav.cli", "run", "--help"], cwd=tree, env=env,
                              capture_output=True, text=True).stdout
    status = _git(tree, "status", "--porcelain", "--untracked-files=no")
    return {"tree": str(tree), "python": info["python"], "drake": info["drake"],
            "git": {"commit": _git(tree, "rev-parse", "HEAD"),
                    "branch": _git(tree, "rev-parse", "--abbrev-ref", "HEAD"),
                    "dirty": None if status is None else bool(status)},
            "figure_switch": figure_switch(run_help)}


def _machine() -> dict:
    return {"cpus": os.cpu_count(), "platform": platform.platform(),
            "machine": platform.machine(), "processor": platform.processor(),
            "node": platform.node()}


def write_json_atomic(path: Path, data: dict) -> None:
    """``data`` as JSON at ``path``, through a temporary file in the same folder."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# -- run ---------------------------------------------------------------------------------------


def _case_names(text: str, option: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in CASES]
    if unknown or not names:
        raise BadInput(f"{option}: unknown case {', '.join(unknown) or repr(text)} "
                       f"(the cases: {', '.join(CASES)})")
    return names


def _check_run_args(args) -> tuple[Path, Path, list[str]]:
    out = Path(args.output).resolve()
    if out.is_dir():
        raise BadInput(f"{args.output}: -o names the JSON file to write, and this is a folder")
    if not out.parent.is_dir():
        raise BadInput(f"{args.output}: the folder {out.parent} does not exist")
    for option, n in (("--repeat", args.repeat), ("--repeat-long", args.repeat_long)):
        if n < 1:
            raise BadInput(f"{option} must be 1 or more, not {n}")
    names = list(CASES) if args.only is None else _case_names(args.only, "--only")
    if args.profile is not None:
        _case_names(args.profile, "--profile")
        if "," in args.profile:
            raise BadInput(f"--profile: one case, not {args.profile!r}")
    tree = Path(args.tree).resolve()
    if not (tree / "lvnav" / "__init__.py").is_file() or not (tree / SCENARIO).is_file():
        raise BadInput(f"{args.tree}: not an lvnav tree (no lvnav/__init__.py or {SCENARIO})")
    return out, tree, names


def _run(args) -> int:
    out, tree, names = _check_run_args(args)
    info = describe_tree(tree, args.python)
    switch = info.pop("figure_switch")
    no_switch = (f"{tree}'s `lvnav run --help` shows no figure switch (--no-figures / "
                 "--figures), so the flights always draw them")
    if args.profile is not None:
        if switch is None and args.profile == "figures":
            raise BadInput(f"--profile figures: {no_switch}")
        return _profile(CASES[args.profile], out, tree, args.python, switch)
    skipped = {}
    if switch is None and "figures" in names:
        if args.only is not None:
            raise BadInput(f"--only figures: {no_switch}")
        names.remove("figures")
        skipped["figures"] = "the tree's lvnav run has no figure switch"
    figures = ({"switch": None, "flights": "figures drawn (no switch in the tree's lvnav run)"}
               if switch is None else
               {"switch": switch, "flights": "figures not drawn: "
                + (" ".join(switch["off"]) or "(the default)")})
    result = {"suite": SUITE, "schema": SCHEMA, "complete": False,
              "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
              **info, "machine": _machine(), "load_average_start": list(os.getloadavg()),
              "repeat": args.repeat, "repeat_long": args.repeat_long,
              "long_cases": [n for n, c in CASES.items() if c.long],
              "figures": figures, "cases": {}, "skipped": skipped}
    try:
        write_json_atomic(out, result)
    except OSError as e:
        raise BadInput(f"{args.output}: cannot be written ({e.strerror or e})") from None
    failed = []
    for name in names:
        case = CASES[name]
        repeats = args.repeat_long if case.long else args.repeat
        print(f"{name}: {repeats} run(s) ...", file=sys.stderr, flush=True)
        figure_args = [] if switch is None else switch["on" if case.figures else "off"]
        entry = measure(case, repeats, tree, args.python, figure_args)
        if case.kind == "flight":
            entry["figures"] = "drawn" if switch is None or case.figures else "not drawn"
        result["cases"][name] = entry
        write_json_atomic(out, result)
        if "error" in entry:
            failed.append(name)
            print(f"{name}: failed: {entry['error']}", file=sys.stderr)
        else:
            print(f"{name}: {_line(entry)}", file=sys.stderr, flush=True)
    drawn, plain = result["cases"].get("figures", {}), result["cases"].get("tight_525", {})
    if "cpu_s" in drawn and "cpu_s" in plain:  # the figures' cost: the difference of medians
        for key in ("cpu_s", "wall_s"):
            figures[f"drawing_{key}"] = drawn[key]["median"] - plain[key]["median"]
    result["complete"] = True
    result["load_average_end"] = list(os.getloadavg())
    write_json_atomic(out, result)
    print(f"wrote {out}")
    if failed:
        print(f"suite.py: error: case(s) failed: {', '.join(failed)} (see {out})",
              file=sys.stderr)
        return EXIT_FAILED
    return 0


def _line(entry: dict) -> str:
    text = (f"CPU {entry['cpu_s']['median']:.2f} s, wall {entry['wall_s']['median']:.2f} s "
            f"(medians of {entry['repeats']})")
    if "sim_time_s" in entry:
        text += (f", {entry['sim_time_s']:.0f} s simulated: {entry['real_time_factor_cpu']:.1f}x"
                 f" real time in CPU, {entry['real_time_factor_wall']:.1f}x in wall")
    return text


def _profile(case: Case, out: Path, tree: Path, python: str, switch: dict | None) -> int:
    """``case`` once under cProfile; the top functions by own time and the .pstats file."""
    stats_path = out.with_name(f"{out.stem}.{case.name}.pstats")
    env = dict(os.environ, PYTHONPATH=str(tree))
    figure_args = [] if switch is None else switch["on" if case.figures else "off"]
    tmp = Path(tempfile.mkdtemp(prefix=f"lvnav-bench-{case.name}-"))
    try:
        argv = _command(case, python, str(tmp / "out"), figure_args)
        if case.kind == "probe":
            script = tmp / "probe.py"
            script.write_text(case.code)
            argv = [python, "-m", "cProfile", "-o", str(stats_path), str(script)]
        else:
            if case.kind == "campaign":  # the runs in the profiled process
                argv[argv.index("--workers") + 1] = "0"
            argv = [python, "-m", "cProfile", "-o", str(stats_path), *argv[1:]]
        t = time_child(argv, tree, env, tmp)
        if t["returncode"] != 0:
            print(f"suite.py: error: {case.name} failed under cProfile: exit status "
                  f"{t['returncode']}: {_last_line(t['stderr'])}", file=sys.stderr)
            return EXIT_FAILED
        sim, _ = _sim_time_s(case, tmp / "out")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    st = pstats.Stats(str(stats_path))
    print(f"{case.name} under cProfile: CPU {t['cpu_s']:.2f} s, wall {t['wall_s']:.2f} s"
          + (f", {sim:.0f} s simulated" if sim is not None else "")
          + f"; {st.total_tt:.2f} s profiled (cProfile adds overhead)")
    st.sort_stats("tottime").print_stats(TOP_FUNCTIONS)
    print(f"wrote {stats_path}")
    return 0


# -- compare -----------------------------------------------------------------------------------


def load_result(path: str) -> dict:
    """A suite result file, checked field by field (BadInput names the first bad one)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: cannot be read ({e.strerror or e})") from None
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}: not JSON (line {e.lineno}: {e.msg})") from None
    if not isinstance(data, dict) or data.get("suite") != SUITE:
        raise BadInput(f"{path}: not a result of this suite (the field 'suite' is not {SUITE!r})")
    cases = data.get("cases")
    if not isinstance(cases, dict):
        raise BadInput(f"{path}: the field 'cases' is missing or not an object")
    for name, entry in cases.items():
        if not isinstance(entry, dict):
            raise BadInput(f"{path}: the field cases.{name} is not an object")
        if "error" in entry:
            continue
        for key in ("cpu_s", "wall_s"):
            _check_median(path, f"cases.{name}.{key}", entry.get(key))
        phases = entry.get("phases", {})
        if not isinstance(phases, dict):
            raise BadInput(f"{path}: the field cases.{name}.phases is not an object")
        for key, value in phases.items():
            _check_median(path, f"cases.{name}.phases.{key}", value, positive=False)
    return data


def _check_median(path: str, field: str, value, positive: bool = True) -> None:
    median = value.get("median") if isinstance(value, dict) else None
    if (not isinstance(median, int | float) or isinstance(median, bool)
            or median < 0 or (positive and median == 0)):
        raise BadInput(f"{path}: the field {field}.median is missing or not a "
                       f"{'positive' if positive else 'non-negative'} number")


def _ratio(old: float | None, new: float | None) -> float | None:
    return None if old is None or new is None else old / new


def compare_rows(old: dict, new: dict) -> list[dict]:
    """One row per case of either file (the suite's order, then any other): the CPU and wall
    medians of each and the speed-ups old / new, with a note for a case missing, failed, or
    simulating a different time in one of them; import_build adds a row per phase."""
    names = [n for n in CASES if n in old["cases"] or n in new["cases"]]
    names += [n for n in {**old["cases"], **new["cases"]} if n not in names]
    rows = []
    for name in names:
        a, b = old["cases"].get(name), new["cases"].get(name)
        notes = []
        for label, entry in (("old", a), ("new", b)):
            if entry is None:
                notes.append(f"missing in {label}")
            elif "error" in entry:
                notes.append(f"failed in {label}: {entry['error']}")
        ok_a = a is not None and "error" not in a
        ok_b = b is not None and "error" not in b
        if ok_a and ok_b and a.get("sim_time_s") != b.get("sim_time_s"):
            notes.append(f"simulated time differs: {a.get('sim_time_s')} s, "
                         f"{b.get('sim_time_s')} s")
        row = {"case": name, "note": "; ".join(notes)}
        for key in ("cpu", "wall"):
            row[f"{key}_old"] = a[f"{key}_s"]["median"] if ok_a else None
            row[f"{key}_new"] = b[f"{key}_s"]["median"] if ok_b else None
            row[f"{key}_speedup"] = _ratio(row[f"{key}_old"], row[f"{key}_new"])
        rows.append(row)
        pa, pb = (a or {}).get("phases", {}), (b or {}).get("phases", {})
        for phase in PHASES:
            if f"{phase}_wall_s" not in pa and f"{phase}_wall_s" not in pb:
                continue
            sub = {"case": f"  {phase}", "note": ""}
            for key in ("cpu", "wall"):
                field = f"{phase}_{key}_s"
                sub[f"{key}_old"] = pa[field]["median"] if field in pa else None
                sub[f"{key}_new"] = pb[field]["median"] if field in pb else None
                sub[f"{key}_speedup"] = _ratio(sub[f"{key}_old"], sub[f"{key}_new"])
            rows.append(sub)
    return rows


def _describe(label: str, path: str, data: dict) -> str:
    git = data.get("git") or {}
    commit = (git.get("commit") or "?")[:12] + (" (dirty)" if git.get("dirty") else "")
    machine = data.get("machine") or {}
    text = (f"{label}: {path}: {commit} {git.get('branch') or ''}, {data.get('date', '?')}, "
            f"{machine.get('cpus', '?')} CPUs, python {data.get('python', '?')}, "
            f"drake {data.get('drake', '?')}, repeat {data.get('repeat', '?')}"
            f"/{data.get('repeat_long', '?')}")
    if not data.get("complete", True):
        text += ", INCOMPLETE"
    return text


def _fmt(x: float | None, spec: str) -> str:
    """``x`` formatted with ``spec`` ("9.2f"), or "-" in the same width."""
    return format(x, spec) if x is not None else "-".rjust(int(spec.split(".")[0]))


def _compare(args) -> int:
    old, new = load_result(args.old), load_result(args.new)
    print(_describe("old", args.old, old))
    print(_describe("new", args.new, new))
    for field in ("machine", "figures"):
        if old.get(field) != new.get(field):
            print(f"note: the two files differ in '{field}': the times may not be comparable")
    print("speed-up = old / new (above 1: the new commit is faster); medians, seconds")
    print(f"{'case':20s} {'CPU old':>9s} {'CPU new':>9s} {'speed-up':>8s} "
          f"{'wall old':>9s} {'wall new':>9s} {'speed-up':>8s}  note")
    for r in compare_rows(old, new):
        print(f"{r['case']:20s} {_fmt(r['cpu_old'], '9.2f')} {_fmt(r['cpu_new'], '9.2f')} "
              f"{_fmt(r['cpu_speedup'], '8.2f')} {_fmt(r['wall_old'], '9.2f')} "
              f"{_fmt(r['wall_new'], '9.2f')} {_fmt(r['wall_speedup'], '8.2f')}  {r['note']}"
              .rstrip())
    return 0


# -- command line ------------------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit status 2
        raise BadInput(message)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="suite.py", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="time the cases and write their JSON")
    run.add_argument("-o", "--output", required=True, help="the JSON file to write")
    run.add_argument("--repeat", type=int, default=5, help="runs per case (default 5)")
    run.add_argument("--repeat-long", type=int, default=1,
                     help="runs of the long cases, reference_orbit and campaign_tight_20 "
                          "(default 1)")
    run.add_argument("--only", metavar="A,B,...", help=f"these cases only ({', '.join(CASES)})")
    run.add_argument("--profile", metavar="CASE",
                     help="time nothing: run CASE once under cProfile, print the top functions "
                          "by own time, write <json stem>.CASE.pstats beside -o")
    run.add_argument("--tree", default=str(REPO),
                     help="the lvnav checkout to measure (default: the one holding this file)")
    run.add_argument("--python", default=sys.executable,
                     help="the interpreter of the children (default: this one)")
    cmp = sub.add_parser("compare", help="compare two JSON files of this suite")
    cmp.add_argument("old")
    cmp.add_argument("new")
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        return _run(args) if args.command == "run" else _compare(args)
    except BadInput as e:
        print(f"suite.py: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
