"""The benchmark suite's own logic (benchmarks/suite.py), without flying anything.

Validated: ``compare`` on two hand-made result files (the speed-up old / new of the CPU and wall
medians, import_build's phases, a case missing from one file, a failed case, a different
simulated time); the input it refuses (a missing file, a file that is not JSON, a JSON that is
not a suite result, a bad field, an unknown case, a bad repeat count, a missing output folder, a
folder that is not an lvnav tree), each with one error line and exit status 2, before anything
runs; the reading of ``lvnav run --help`` for a figure switch; that a child's CPU time counts
the processes it waited for (a campaign's workers); and ``run`` and ``--profile`` end to end on a
stand-in tree whose ``lvnav`` command only writes the files a run or a campaign leaves, in no
time (the commands it is given, in its folder, the simulated times read back, a failed case).
"""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUITE_PY = ROOT / "benchmarks" / "suite.py"

_spec = importlib.util.spec_from_file_location("bench_suite", SUITE_PY)
suite = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = suite  # benchmarks/ is not a package; its dataclasses need the module
_spec.loader.exec_module(suite)


def _entry(cpu, wall, sim=None, **extra):
    e = {"repeats": 3, "cpu_s": {"median": cpu, "min": cpu, "max": cpu, "runs": [cpu] * 3},
         "wall_s": {"median": wall, "min": wall, "max": wall, "runs": [wall] * 3}, **extra}
    if sim is not None:
        e["sim_time_s"] = sim
    return e


def _phase(x):
    return {"median": x, "min": x, "max": x, "runs": [x]}


def _result(cases, commit="a" * 40):
    return {"suite": suite.SUITE, "schema": suite.SCHEMA, "complete": True,
            "date": "2026-01-01T00:00:00+00:00", "git": {"commit": commit, "dirty": False},
            "machine": {"cpus": 2}, "repeat": 3, "repeat_long": 1, "cases": cases}


@pytest.fixture
def files(tmp_path):
    old = _result({
        "ins_525": _entry(50.0, 60.0, sim=525.0),
        "tight_525": _entry(90.0, 100.0, sim=525.0),
        "import_build": _entry(5.0, 8.0, phases={"import_wall_s": _phase(2.0),
                                                 "import_cpu_s": _phase(1.5),
                                                 "build_wall_s": _phase(5.0),
                                                 "build_cpu_s": _phase(3.0)}),
        "reference_orbit": _entry(300.0, 320.0, sim=3700.0),
        "campaign_tight_20": {"error": "exit status 1: boom"},
    })
    new = _result({
        "ins_525": _entry(25.0, 40.0, sim=525.0),
        "tight_525": _entry(120.0, 80.0, sim=525.0),
        "import_build": _entry(4.0, 10.0, phases={"import_wall_s": _phase(1.0),
                                                  "import_cpu_s": _phase(0.5),
                                                  "build_wall_s": _phase(4.0),
                                                  "build_cpu_s": _phase(2.0)}),
        "reference_orbit": _entry(310.0, 330.0, sim=3600.0),
        "campaign_tight_20": _entry(400.0, 250.0, sim=10500.0),
        "figures": _entry(100.0, 110.0, sim=525.0),
    }, commit="b" * 40)
    paths = tmp_path / "old.json", tmp_path / "new.json"
    for path, data in zip(paths, (old, new), strict=True):
        path.write_text(json.dumps(data))
    return paths


def test_compare_speedups_are_old_over_new(files):
    rows = {r["case"]: r for r in suite.compare_rows(*map(suite.load_result, map(str, files)))}
    assert rows["ins_525"]["cpu_speedup"] == pytest.approx(2.0)
    assert rows["ins_525"]["wall_speedup"] == pytest.approx(1.5)
    assert rows["tight_525"]["cpu_speedup"] == pytest.approx(0.75)  # slower in CPU
    assert rows["tight_525"]["wall_speedup"] == pytest.approx(1.25)
    assert rows["ins_525"]["note"] == rows["tight_525"]["note"] == ""
    assert rows["  import"]["cpu_speedup"] == pytest.approx(3.0)
    assert rows["  import"]["wall_speedup"] == pytest.approx(2.0)
    assert rows["  build"]["cpu_speedup"] == pytest.approx(1.5)
    assert rows["import_build"]["wall_speedup"] == pytest.approx(0.8)


def test_compare_flags_missing_failed_and_different_cases(files):
    rows = {r["case"]: r for r in suite.compare_rows(*map(suite.load_result, map(str, files)))}
    assert rows["figures"]["note"] == "missing in old"
    assert rows["figures"]["cpu_old"] is None and rows["figures"]["cpu_speedup"] is None
    assert rows["figures"]["cpu_new"] == 100.0
    assert rows["campaign_tight_20"]["note"].startswith("failed in old: exit status 1")
    assert rows["campaign_tight_20"]["wall_speedup"] is None
    assert "simulated time differs" in rows["reference_orbit"]["note"]
    order = [r["case"] for r in suite.compare_rows(*map(suite.load_result, map(str, files)))]
    assert order.index("ins_525") < order.index("tight_525") < order.index("figures")


def test_compare_prints_the_table(files, capsys):
    assert suite.main(["compare", str(files[0]), str(files[1])]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()[3:] if line.strip()}
    assert lines["ins_525"].split()[1:7] == ["50.00", "25.00", "2.00", "60.00", "40.00", "1.50"]
    assert lines["figures"].split()[1:7] == ["-", "100.00", "-", "-", "110.00", "-"]
    assert lines["figures"].endswith("missing in old")
    assert lines["figures"].index("missing") == lines["case"].index("note")  # the columns align
    assert "aaaaaaaaaaaa" in out and "bbbbbbbbbbbb" in out


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, str(SUITE_PY), *args], capture_output=True, text=True,
                          cwd=cwd, timeout=60)


def _one_error_line(done, *words):
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("suite.py: error: "), done.stderr
    assert "Traceback" not in done.stderr
    for word in words:
        assert word in lines[0], lines[0]


def test_compare_refuses_bad_files(tmp_path, files):
    good = str(files[0])
    _one_error_line(_cli("compare", str(tmp_path / "nope.json"), good), "nope.json",
                    "no such file")
    garbage = tmp_path / "garbage.json"
    garbage.write_text("{not json")
    _one_error_line(_cli("compare", good, str(garbage)), "garbage.json", "not JSON")
    other = tmp_path / "summary.json"
    other.write_text(json.dumps({"sim_time_s": 525.0}))
    _one_error_line(_cli("compare", good, str(other)), "summary.json", "'suite'")
    bad = _result({"ins_525": {"cpu_s": {"median": "fast"}, "wall_s": {"median": 1.0}}})
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    _one_error_line(_cli("compare", str(tmp_path / "bad.json"), good), "bad.json",
                    "cases.ins_525.cpu_s.median")
    bad["cases"]["ins_525"] = _entry(1.0, 1.0, phases={"build_cpu_s": [0.5]})
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    _one_error_line(_cli("compare", good, str(tmp_path / "bad.json")), "bad.json",
                    "cases.ins_525.phases.build_cpu_s")
    _one_error_line(_cli("compare", good), "new")


def test_run_refuses_bad_arguments_before_running_anything(tmp_path):
    out = str(tmp_path / "bench.json")
    _one_error_line(_cli("run", "-o", out, "--only", "ins_525,warp"), "--only", "warp")
    _one_error_line(_cli("run", "-o", out, "--profile", "warp"), "--profile", "warp")
    _one_error_line(_cli("run", "-o", out, "--repeat", "0"), "--repeat")
    _one_error_line(_cli("run", "-o", str(tmp_path / "no" / "b.json")), "does not exist")
    _one_error_line(_cli("run", "-o", out, "--tree", str(tmp_path)), "not an lvnav tree")
    _one_error_line(_cli("run", "-o", out, "--repeat", "many"), "--repeat")
    _one_error_line(_cli("run", "--only", "import"), "-o")
    _one_error_line(_cli("run", "-o", out, "--python", str(tmp_path / "nopython")), "--python")
    assert not Path(out).exists()


@pytest.mark.parametrize("help_text, off, on", [
    ("  --quiet   no progress\n  -o OUTPUT", None, None),
    ("  --no-figures  skip the figures\n", ["--no-figures"], []),
    ("  --figures, --no-figures  draw the figures\n", ["--no-figures"], ["--figures"]),
    ("  --figures   draw the figures (off by default)\n", [], ["--figures"]),
    ("  --figures-dir DIR  where\n", None, None),
])
def test_figure_switch_is_read_from_the_help(help_text, off, on):
    switch = suite.figure_switch(help_text)
    if off is None:
        assert switch is None
    else:
        assert switch == {"off": off, "on": on}


def test_child_cpu_counts_the_processes_it_waited_for(tmp_path):
    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass\n"
    code = f"import subprocess, sys; subprocess.run([sys.executable, '-c', {burn!r}], check=True)"
    t = suite.time_child([sys.executable, "-c", code], tmp_path, dict(os.environ), tmp_path)
    assert t["returncode"] == 0, t["stderr"]
    assert t["cpu_s"] >= 0.3  # the grandchild's 0.3 s, which the child itself did not spend
    assert t["wall_s"] >= 0.3


def test_stats_and_atomic_write(tmp_path):
    s = suite.stats([3.0, 1.0, 2.0, 10.0])
    assert (s["median"], s["min"], s["max"]) == (2.5, 1.0, 10.0)
    path = tmp_path / "r.json"
    suite.write_json_atomic(path, {"x": 1})
    suite.write_json_atomic(path, {"x": 2})
    assert json.loads(path.read_text()) == {"x": 2}
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


FAKE_CLI = """\
import argparse, json, sys
from pathlib import Path

p = argparse.ArgumentParser(prog="lvnav")
sub = p.add_subparsers(dest="command", required=True)
run = sub.add_parser("run")
mc = sub.add_parser("montecarlo")
for sp in (run, mc):
    sp.add_argument("scenario")
    sp.add_argument("--set", action="append", default=[])
    sp.add_argument("-o")
    sp.add_argument("--quiet", action="store_true")
run.add_argument("--seed", type=int)
run.add_argument("--no-figures", action="store_true", help="do not draw the figures")
for flag in ("--runs", "--first-seed", "--workers"):
    mc.add_argument(flag, type=int)
a = p.parse_args()
with open("calls.log", "a") as log:  # in the working directory: the tree
    log.write(json.dumps(sys.argv[1:]) + "\\n")
if "integration=none" in a.set and Path("fail_ins").exists():
    sys.exit("lvnav: error: the INS flight broke")
end = [float(s.split("=")[1]) for s in a.set if s.startswith("simulation.end_time_s=")]
out = Path(a.o)
out.mkdir(parents=True)
if a.command == "run":
    (out / "summary.json").write_text(json.dumps({"sim_time_s": end[0] if end else 3700.0}))
else:
    (out / "runs").mkdir()
    for seed in range(a.first_seed, a.first_seed + a.runs):
        record = {"seed": seed, "summary": {"sim_time_s": end[0]}}
        (out / "runs" / f"seed_{seed:06d}.json").write_text(json.dumps(record))
"""


@pytest.fixture
def fake_tree(tmp_path):
    tree = tmp_path / "tree"
    (tree / "lvnav").mkdir(parents=True)
    (tree / "scenarios").mkdir()
    (tree / "scenarios" / "vv01_lares.yaml").write_text("name: stand-in\n")
    (tree / "lvnav" / "__init__.py").write_text("")
    (tree / "lvnav" / "cli.py").write_text(FAKE_CLI)
    (tree / "lvnav" / "diagram.py").write_text("def build_diagram(scenario):\n    return None\n")
    (tree / "lvnav" / "scenario.py").write_text(
        "def load_scenario(path, overrides, seed):\n    return open(path).read()\n")
    return tree


def _calls(tree):
    return [json.loads(line) for line in (tree / "calls.log").read_text().splitlines()]


def test_run_end_to_end_on_a_stand_in_tree(fake_tree, tmp_path):
    out = tmp_path / "bench.json"
    done = _cli("run", "-o", str(out), "--tree", str(fake_tree), "--repeat", "2")
    assert done.returncode == 0, done.stderr
    result = suite.load_result(str(out))
    assert result["complete"] and result["tree"] == str(fake_tree)
    assert list(result["cases"]) == list(suite.CASES)
    assert result["figures"]["switch"] == {"off": ["--no-figures"], "on": []}
    cases = result["cases"]
    for name, case in cases.items():
        long = name in ("reference_orbit", "campaign_tight_20")
        assert case["repeats"] == (1 if long else 2), name
        assert len(case["cpu_s"]["runs"]) == case["repeats"]
        assert case["cpu_s"]["min"] <= case["cpu_s"]["median"] <= case["cpu_s"]["max"]
    assert cases["ins_525"]["sim_time_s"] == 525.0
    assert cases["reference_orbit"]["sim_time_s"] == 3700.0
    assert cases["campaign_tight_20"]["sim_time_s"] == 20 * 525.0
    assert cases["campaign_tight_20"]["runs"] == 20
    assert cases["tight_525"]["real_time_factor_cpu"] == pytest.approx(
        525.0 / cases["tight_525"]["cpu_s"]["median"])
    assert "sim_time_s" not in cases["import"]
    assert set(cases["import_build"]["phases"]) == {
        f"{p}_{k}_s" for p in suite.PHASES for k in ("wall", "cpu")}
    assert cases["tight_525"]["figures"] == "not drawn"
    assert cases["figures"]["figures"] == "drawn"
    assert "drawing_cpu_s" in result["figures"]
    calls = _calls(fake_tree)  # what the stand-in lvnav was given, flight by flight
    flights = [c for c in calls if c[0] == "run"]
    assert len(flights) == 2 + 2 + 2 + 1
    assert sum("--no-figures" in c for c in flights) == 2 + 2 + 1  # all but the figures case
    campaign = [c for c in calls if c[0] == "montecarlo"]
    assert len(campaign) == 1 and campaign[0][campaign[0].index("--workers") + 1] == "2"


def test_a_failed_case_is_recorded_and_the_others_run(fake_tree, tmp_path):
    (fake_tree / "fail_ins").touch()
    out = tmp_path / "bench.json"
    done = _cli("run", "-o", str(out), "--tree", str(fake_tree), "--repeat", "1",
                "--only", "ins_525,tight_525")
    assert done.returncode == 1
    assert "ins_525" in done.stderr.strip().splitlines()[-1]
    cases = suite.load_result(str(out))["cases"]
    assert cases["ins_525"]["error"] == "exit status 1: lvnav: error: the INS flight broke"
    assert cases["tight_525"]["sim_time_s"] == 525.0


def test_profile_writes_the_stats_beside_the_json(fake_tree, tmp_path):
    out = tmp_path / "bench.json"
    done = _cli("run", "-o", str(out), "--tree", str(fake_tree), "--profile",
                "campaign_tight_20")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "bench.campaign_tight_20.pstats").is_file()
    assert "tottime" in done.stdout and "10500 s simulated" in done.stdout
    assert not out.exists()  # a profile times nothing
    (call,) = _calls(fake_tree)
    assert call[call.index("--workers") + 1] == "0"  # the runs in the profiled process
