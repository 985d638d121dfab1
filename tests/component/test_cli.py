"""The ``lvnav`` command: bad input, ``run`` and its result files, ``diagram``, atomic writes."""

import copy
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import REFERENCE
from scipy.io import netcdf_file

from lvnav import messages as msg
from lvnav.cli import graphviz_string, main
from lvnav.diagram import build_diagram
from lvnav.results import atomic_path, read_timeseries, write_json, write_text, write_timeseries
from lvnav.scenario import load_scenario

REFERENCE_DATA = yaml.safe_load(REFERENCE.read_text(encoding="utf-8"))
RESULT_FILES = {"summary.json", "timeseries.nc", "scenario.yaml", "flight.png", "flight.svg",
                "ascent.png", "ascent.svg"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
has_graphviz = pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz dot not on PATH")


def leftovers(folder):
    """Temporary files of atomic writes left in ``folder``."""
    return [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]


def write_variant(folder, mutate, name="bad.yaml"):
    data = copy.deepcopy(REFERENCE_DATA)
    mutate(data)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


# ---------------------------------------------------------------------------------------------
# Bad input: exit 2, one line on stderr naming the file and the field, nothing on disk
# ---------------------------------------------------------------------------------------------


def _stage1(key, value):
    def mutate(d):
        d["vehicle"]["stages"][1][key] = value
    return mutate


def _wind_not_increasing(d):
    d["environment"]["wind"]["altitude_m"][3] = 2000.0


def _unknown_top(d):
    d["colour"] = "red"


# (id, mutation of the file or None for the reference, extra arguments, field named)
BAD_CLI = [
    ("unknown top-level key", _unknown_top, [], "colour"),
    ("unknown stage key", _stage1("dry_mass", 1.0), [], "vehicle.stages[1].dry_mass"),
    ("string for a float", _stage1("dry_mass_kg", "heavy"), [], "vehicle.stages[1].dry_mass_kg"),
    ("negative dry mass", _stage1("dry_mass_kg", -1.0), [], "vehicle.stages[1].dry_mass_kg"),
    ("wind table not increasing", _wind_not_increasing, [], "environment.wind.altitude_m[3]"),
    ("--set rate off the clock", None, ["--set", "rates.guidance_hz=7"], "rates.guidance_hz"),
    ("--set unknown field", None, ["--set", "simulation.nope=1"], "simulation.nope"),
    ("--set bad value type", None, ["--set", "simulation.end_time_s=abc"],
     "simulation.end_time_s"),
    ("--set list element", None, ["--set", "vehicle.stages.0.dry_mass_kg=-1"],
     "vehicle.stages[0].dry_mass_kg"),
    ("--seed negative", None, ["--seed", "-1"], "seed"),
]


def check_bad_input(capsys, rc, source, field, out):
    captured = capsys.readouterr()
    assert rc == 2
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("lvnav: error: "), lines[0]
    assert str(source) in lines[0]
    assert field in lines[0]
    assert "Traceback" not in captured.err
    assert captured.out == ""
    assert not out.exists()
    return lines[0]


@pytest.mark.parametrize(("mutate", "extra", "field"), [c[1:] for c in BAD_CLI],
                         ids=[c[0] for c in BAD_CLI])
def test_run_bad_input(tmp_path, capsys, mutate, extra, field):
    """A bad value given on the command line is named as given (``--set ...``, ``--seed``)."""
    path = REFERENCE if mutate is None else write_variant(tmp_path, mutate)
    source = " ".join(extra) if mutate is None else path
    out = tmp_path / "results"
    rc = main(["run", str(path), "-o", str(out), *extra])
    check_bad_input(capsys, rc, source, field, out)


@pytest.mark.parametrize(("mutate", "extra", "field"), [BAD_CLI[1][1:], BAD_CLI[5][1:]],
                         ids=[BAD_CLI[1][0], BAD_CLI[5][0]])
def test_diagram_bad_input(tmp_path, capsys, mutate, extra, field):
    path = REFERENCE if mutate is None else write_variant(tmp_path, mutate)
    source = " ".join(extra) if mutate is None else path
    out = tmp_path / "figures" / "graph.svg"
    rc = main(["diagram", str(path), "-o", str(out), *extra])
    check_bad_input(capsys, rc, source, field, out.parent)


def test_run_invalid_yaml(tmp_path, capsys):
    source = tmp_path / "broken.yaml"
    source.write_text("name: broken\nseed: [1\n", encoding="utf-8")
    out = tmp_path / "results"
    rc = main(["run", str(source), "-o", str(out)])
    check_bad_input(capsys, rc, source, "line ", out)


def test_run_missing_file(tmp_path, capsys):
    source = tmp_path / "absent.yaml"
    out = tmp_path / "results"
    rc = main(["run", str(source), "-o", str(out)])
    check_bad_input(capsys, rc, source, "absent.yaml", out)


def test_run_file_not_utf8(tmp_path, capsys):
    source = tmp_path / "latin1.yaml"
    source.write_bytes("name: caf\u00e9\n".encode("latin-1"))
    out = tmp_path / "results"
    rc = main(["run", str(source), "-o", str(out)])
    check_bad_input(capsys, rc, source, "latin1.yaml", out)


def test_bad_input_as_a_subprocess(tmp_path):
    out = tmp_path / "results"
    done = subprocess.run([sys.executable, "-m", "lvnav.cli", "run", str(REFERENCE), "-o",
                           str(out), "--set", "vehicle.stages.2.propellant_mass_kg=-5"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert done.stderr.splitlines() == [
        "lvnav: error: --set vehicle.stages.2.propellant_mass_kg=-5: "
        "vehicle.stages[2].propellant_mass_kg: must be positive, got -5.0"]
    assert not out.exists()


def test_run_output_is_an_existing_file(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("not a folder\n", encoding="utf-8")
    rc = main(["run", str(REFERENCE), "-o", str(out), "--quiet",
               "--set", "simulation.end_time_s=2"])
    err = capsys.readouterr().err
    assert rc != 0
    assert err.startswith("lvnav: error: ") and str(out) in err
    assert out.read_text(encoding="utf-8") == "not a folder\n"


# ---------------------------------------------------------------------------------------------
# lvnav run
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A 40 s flight with --seed 7, run once for the tests that read its results."""
    out = tmp_path_factory.mktemp("run") / "vv01"
    rc = main(["run", str(REFERENCE), "-o", str(out), "--seed", "7",
               "--set", "simulation.end_time_s=40", "--quiet"])
    assert rc == 0
    return out


def test_run_writes_the_result_files(short_run):
    names = {p.name for p in short_run.iterdir()}
    assert RESULT_FILES <= names
    assert leftovers(short_run) == []
    for stem in ("flight", "ascent"):
        assert (short_run / f"{stem}.png").read_bytes().startswith(PNG_MAGIC)
        svg = (short_run / f"{stem}.svg").read_text(encoding="utf-8")
        assert "<svg" in svg and svg.rstrip().endswith("</svg>")


def test_the_ins_run_writes_the_navigation_error_figures_and_series(short_run):
    """The reference scenario flies the SINS: the four figures of the paper's Fig. 6-9 and the
    error series (with units) are written; before the terminal point the summary has no
    navigation_error (it is measured at the Z9 separation)."""
    s = json.loads((short_run / "summary.json").read_text(encoding="utf-8"))
    assert s["navigation"] == "sins"
    assert "navigation_error" not in s
    for stem in ("navigation_error_x", "navigation_error_y", "navigation_error_z",
                 "navigation_error_radius"):
        assert (short_run / f"{stem}.png").read_bytes().startswith(PNG_MAGIC)
        assert (short_run / f"{stem}.svg").exists()
    data = read_timeseries(short_run / "navigation_error.nc")
    t = data["time"]
    assert t[0] == pytest.approx(0.0) and t[-1] == pytest.approx(39.5)
    assert np.all(np.diff(t) == pytest.approx(0.5))
    assert np.all(data["navigation_error.valid"] == 1.0)
    dp = np.column_stack([data[f"navigation_error.dp_L_{i}"] for i in range(3)])
    assert 0.0 < np.linalg.norm(dp[-1]) < 100.0  # 40 s of a tactical-grade SINS
    with netcdf_file(str(short_run / "navigation_error.nc"), "r", mmap=False) as f:
        assert f.variables["navigation_error.dp_L_0"].units.decode() == "m"
    # the reference scenario carries the GPS receiver: its visibility figure
    assert (short_run / "gps_visibility.png").read_bytes().startswith(PNG_MAGIC)
    assert s["gps"]["epochs_without_solution"] == 0 and s["gps"]["min_satellites_ascent"] >= 4


def test_summary_of_a_short_flight(short_run):
    s = json.loads((short_run / "summary.json").read_text(encoding="utf-8"))
    assert s["seed"] == 7
    assert s["scenario"] == "vv01_lares"
    assert s["sim_time_s"] == pytest.approx(40.0)
    assert s["wall_time_s"] > 0.0
    events = s["events"]
    assert all(set(e) == {"name", "t_s"} for e in events)
    times = [e["t_s"] for e in events]
    assert times == sorted(times)
    assert all(0.0 <= t <= 40.0 for t in times)
    by_name = {e["name"]: e["t_s"] for e in events}
    assert by_name["lift_off"] == 0.0
    assert 25.0 < by_name["mach_1"] < 37.0  # VV01 went supersonic near 31 s
    assert "p80_separation" not in by_name  # at 114.8 s, after the end
    last = s["last_event"]
    assert last["name"] == "lift_off"
    assert last["t_s"] == 0.0
    assert last["altitude_km"] == pytest.approx(0.020, abs=0.002)  # the pad, 20 m
    assert last["mass_kg"] == pytest.approx(137e3, rel=0.01)  # the lift-off mass, 137 t
    assert last["stage"] == 1
    assert s["final_state"]["mass_kg"] < last["mass_kg"]


def test_timeseries_has_units(short_run):
    path = short_run / "timeseries.nc"
    data = read_timeseries(path)
    t = data["time"]
    assert t[0] == pytest.approx(0.0)
    assert t[-1] == pytest.approx(40.0)
    assert np.all(np.diff(t) > 0)
    expected = {"time"} | {f"truth.{f}" for f in msg.TRUTH_STATE.fields} | {
        f"flight.{f}" for f in msg.FLIGHT_QUANTITIES.fields}
    assert set(data) == expected
    assert all(v.shape == t.shape for v in data.values())
    assert data["truth.mass"][0] > data["truth.mass"][-1]
    with netcdf_file(str(path), "r", mmap=False) as f:
        assert f.seed == b"7"
        units = {name: var.units.decode() for name, var in f.variables.items()}
    assert units["time"] == "s"
    assert all(units.values()), [k for k, u in units.items() if not u]
    assert units["truth.mass"] == "kg"
    layout = msg.TRUTH_STATE
    assert [units[f"truth.{f}"] for f in layout.fields] == layout.units


def test_scenario_yaml_is_the_scenario_run(short_run):
    written = load_scenario(short_run / "scenario.yaml")
    assert written == load_scenario(REFERENCE, ["simulation.end_time_s=40"], seed=7)
    assert written.seed == 7
    assert written.simulation.end_time_s == 40.0


@pytest.mark.slow
def test_run_prints_a_summary_and_honours_set(tmp_path, capsys):
    out = tmp_path / "results"
    rc = main(["run", str(REFERENCE), "-o", str(out), "--set", "simulation.end_time_s=30"])
    captured = capsys.readouterr()
    assert rc == 0
    assert "lift_off" in captured.out
    assert f"results in {out}" in captured.out
    assert "Traceback" not in captured.err
    s = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert s["sim_time_s"] == pytest.approx(30.0)
    assert s["seed"] == 1  # the file's
    assert all(e["t_s"] <= 30.0 for e in s["events"])
    assert "mach_1" not in {e["name"] for e in s["events"]}  # not yet supersonic at 30 s


@pytest.mark.slow
def test_run_through_the_staging_events(tmp_path):
    out = tmp_path / "results"
    rc = main(["run", str(REFERENCE), "-o", str(out), "--quiet",
               "--set", "simulation.end_time_s=350",
               "--set", "simulation.extend_past_injection=false"])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    names = [e["name"] for e in s["events"]]
    staging = ["lift_off", "p80_separation", "z23_ignition", "z23_separation", "z9_ignition",
               "fairing_jettison", "z9_separation"]
    assert [n for n in names if n in staging] == staging
    by_name = {e["name"]: e["t_s"] for e in s["events"]}
    assert by_name["p80_separation"] == pytest.approx(114.8)  # the VV01 timeline
    assert by_name["z9_separation"] == pytest.approx(347.1)
    last = s["last_event"]
    assert last["name"] == "z9_separation"
    assert last["t_s"] == pytest.approx(347.1)
    assert last["stage"] == 3  # the state just before the separation
    assert last["altitude_km"] > 100.0
    assert last["mass_kg"] < 20e3


@pytest.mark.slow
def test_run_as_a_subprocess(tmp_path):
    out = tmp_path / "results"
    done = subprocess.run([sys.executable, "-m", "lvnav.cli", "run", str(REFERENCE), "-o",
                           str(out), "--seed", "3", "--set", "simulation.end_time_s=5"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert RESULT_FILES <= {p.name for p in out.iterdir()}
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["seed"] == 3


# ---------------------------------------------------------------------------------------------
# lvnav diagram
# ---------------------------------------------------------------------------------------------


def test_diagram_dot(tmp_path, capsys, vv01):
    out = tmp_path / "graphs" / "vv01.dot"
    assert main(["diagram", str(REFERENCE), "-o", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    dot = out.read_text(encoding="utf-8")
    assert dot.startswith("digraph")
    assert dot == graphviz_string(build_diagram(vv01))
    assert leftovers(out.parent) == []
    assert sorted(p.name for p in out.parent.iterdir()) == ["vv01.dot"]


@has_graphviz
@pytest.mark.parametrize("fmt", ["svg", "png"])
def test_diagram_renders(tmp_path, capsys, fmt):
    out = tmp_path / f"vv01.{fmt}"
    assert main(["diagram", str(REFERENCE), "-o", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    assert out.with_suffix(".dot").read_text(encoding="utf-8").startswith("digraph")
    if fmt == "svg":
        svg = out.read_text(encoding="utf-8")
        assert "<svg" in svg and svg.rstrip().endswith("</svg>")
    else:
        assert out.read_bytes().startswith(PNG_MAGIC)
    assert leftovers(tmp_path) == []


def test_diagram_bad_suffix(tmp_path, capsys):
    out = tmp_path / "vv01.pdf"
    rc = main(["diagram", str(REFERENCE), "-o", str(out)])
    captured = capsys.readouterr()
    assert rc == 2
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("lvnav: error: ")
    assert str(out) in lines[0]
    assert "Traceback" not in captured.err
    assert list(tmp_path.iterdir()) == []  # not even the .dot


# ---------------------------------------------------------------------------------------------
# Atomic writes
# ---------------------------------------------------------------------------------------------


def test_atomic_path_renames_into_place(tmp_path):
    target = tmp_path / "sub" / "result.txt"
    with atomic_path(target) as tmp:
        assert tmp.parent == target.parent  # same folder: the rename is atomic
        assert tmp != target
        tmp.write_text("new\n", encoding="utf-8")
        assert not target.exists()  # nothing at the target until the block succeeds
    assert target.read_text(encoding="utf-8") == "new\n"
    assert not tmp.exists()
    assert leftovers(target.parent) == []
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # a normal file's mode


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_atomic_path_failure_leaves_the_target_untouched(tmp_path, error):
    target = tmp_path / "result.txt"
    target.write_text("old\n", encoding="utf-8")
    with pytest.raises(error), atomic_path(target) as tmp:
        tmp.write_text("half", encoding="utf-8")
        assert target.read_text(encoding="utf-8") == "old\n"
        raise error("interrupted")
    assert target.read_text(encoding="utf-8") == "old\n"
    assert not tmp.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.txt"]


def test_failed_new_file_leaves_nothing(tmp_path):
    target = tmp_path / "new.json"
    with pytest.raises(ValueError), atomic_path(target) as tmp:
        tmp.write_text("{", encoding="utf-8")
        raise ValueError("boom")
    assert list(tmp_path.iterdir()) == []


def test_write_helpers_replace_whole_files(tmp_path):
    path = tmp_path / "a" / "b.json"
    write_json(path, {"x": 1})
    write_json(path, {"y": [1, 2]})
    assert json.loads(path.read_text(encoding="utf-8")) == {"y": [1, 2]}
    write_text(tmp_path / "c.txt", "text")
    assert (tmp_path / "c.txt").read_text(encoding="utf-8") == "text"
    assert leftovers(path.parent) == [] and leftovers(tmp_path) == []


def test_failed_timeseries_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "timeseries.nc"
    layout = msg.ENGINE_COMMAND
    t = np.array([0.0, 1.0, 2.0])
    write_timeseries(path, t, {"cmd": (layout, np.ones((3, layout.size)))}, {"seed": "1"})
    before = path.read_bytes()
    assert read_timeseries(path)["cmd.throttle"].tolist() == [1.0, 1.0, 1.0]
    bad = np.ones((2, layout.size))  # fewer rows than times: fails while writing
    with pytest.raises((ValueError, IndexError)):
        write_timeseries(path, t, {"cmd": (layout, bad)}, {"seed": "2"})
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.nc"]


# ---------------------------------------------------------------------------------------------
# Issue 18: bad input found before the simulation; reruns; results of one run only
# ---------------------------------------------------------------------------------------------

FLASH = ["--quiet", "--no-figures", "--set", "simulation.end_time_s=2",
         "--set", "simulation.extend_past_injection=false"]
"""A two-second flight of the reference scenario, no figures: for the tests of the run's files."""


@pytest.fixture
def no_flight(monkeypatch):
    """Fail the test if the diagram is built or flown: the error must come before."""
    from lvnav import diagram, simulation

    def flown(*args, **kwargs):
        raise AssertionError("the run was built or simulated before its input was checked")
    monkeypatch.setattr(diagram, "build_diagram", flown)
    monkeypatch.setattr(simulation, "simulate", flown)


def test_run_truncated_scenario_is_bad_input(tmp_path, capsys):
    text = REFERENCE.read_text(encoding="utf-8")
    source = tmp_path / "cut.yaml"
    source.write_text(text[:text.index("\nrates:")] + "\n", encoding="utf-8")
    out = tmp_path / "results"
    rc = main(["run", str(source), "-o", str(out), *FLASH])
    check_bad_input(capsys, rc, source, "rates: the section is missing", out)


@pytest.mark.parametrize(("extra", "source", "field"), [
    (["--set", "rates.imu_hz=50"], "--set rates.imu_hz=50", "rates.imu_hz"),
    (["--set", "simulation=5", "--set", "simulation.end_time_s=3"],
     "--set simulation.end_time_s=3", "simulation: expected a mapping"),
    (["--set", "simulation.log_period_s=100"], "--set simulation.log_period_s=100",
     "simulation.log_period_s"),
    (["--set", "simulation.end_time_s=1e7"], "--set simulation.end_time_s=1e7",
     "simulation.end_time_s: must be at most"),
    (["--set", "simulation.end_time_s=1e308"], "--set simulation.end_time_s=1e308",
     "simulation.end_time_s: 1e+308 is beyond"),
])
def test_run_values_the_build_rejected_are_bad_input(tmp_path, capsys, no_flight, extra,
                                                     source, field):
    """Values that failed while building or writing (a traceback, or a partial folder of
    log_period_s > the run) are rejected at load time, by the override that gave them."""
    out = tmp_path / "results"
    rc = main(["run", str(REFERENCE), "-o", str(out), *FLASH, *extra])
    check_bad_input(capsys, rc, source, field, out)
    assert list(tmp_path.iterdir()) == []


def _read_only(folder):
    folder.mkdir()
    folder.chmod(0o555)
    return folder


@pytest.mark.parametrize("where", ["under a file", "name too long", "read-only"])
def test_run_output_that_cannot_be_written_is_found_before_the_flight(tmp_path, capsys,
                                                                      no_flight, where):
    (tmp_path / "file").write_text("a file\n", encoding="utf-8")
    if where == "read-only" and os.geteuid() == 0:
        pytest.skip("root writes into a read-only folder")
    out = {"under a file": lambda: tmp_path / "file" / "results",
           "name too long": lambda: tmp_path / "new" / ("x" * 300),
           "read-only": lambda: _read_only(tmp_path / "locked") / "results"}[where]()
    rc = main(["run", str(REFERENCE), "-o", str(out), *FLASH])
    captured = capsys.readouterr()
    assert rc == 2
    assert captured.err.startswith(f"lvnav: error: {out}: cannot write the results there")
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert sorted(p.name for p in tmp_path.iterdir()) == (
        ["file", "locked"] if where == "read-only" else ["file"]), "nothing left behind"


def _earlier_run(out):
    """A folder holding the results of an earlier INS run (its navigation error and figures)
    and a file of the user's."""
    out.mkdir()
    for name in ("summary.json", "timeseries.nc", "navigation_error.nc", "scenario.yaml",
                 "logs.npz", "flight.png", "navigation_error_x.svg", "gps_visibility.png"):
        (out / name).write_text("the earlier run's\n", encoding="utf-8")
    (out / "notes.txt").write_text("the user's own\n", encoding="utf-8")


def test_a_rerun_leaves_no_file_of_the_earlier_run(tmp_path):
    """A perfect-navigation run writes no navigation_error.nc: the earlier run's must not stay
    beside the new summary.json; a file that no run writes stays."""
    out = tmp_path / "run"
    _earlier_run(out)
    assert main(["run", str(REFERENCE), "-o", str(out), *FLASH,
                 "--set", "navigation=perfect", "--set", "gps.enabled=false"]) == 0
    assert {p.name for p in out.iterdir()} == {"summary.json", "timeseries.nc",
                                               "scenario.yaml", "logs.npz", "notes.txt"}
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["navigation"] == (
        "perfect")


def test_a_run_that_fails_leaves_the_earlier_run_whole(tmp_path, monkeypatch):
    """A failure while writing the results (here the second time series) leaves the earlier
    run as it was, and nothing of the new one, in the folder or beside it."""
    from lvnav import results

    out = tmp_path / "run"
    _earlier_run(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    write = results.write_timeseries
    calls = []

    def fails_second(path, *args):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        write(path, *args)
    monkeypatch.setattr(results, "write_timeseries", fails_second)
    with pytest.raises(OSError):
        main(["run", str(REFERENCE), "-o", str(out), *FLASH])
    assert len(calls) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_a_run_s_scenario_yaml_reruns_bit_for_bit(tmp_path):
    """The scenario.yaml that a run writes loads again and flies the same run: the same log
    arrays and the same summary (its wall-clock fields aside). The faults have no end_s (an
    infinite one)."""
    first, second = tmp_path / "first", tmp_path / "second"
    extra = ["--set", "gps.faults=[{kind: satellite_limit, start_s: 1, max_satellites: 5}]",
             "--set", "integration=loose", "--seed", "11"]
    assert main(["run", str(REFERENCE), "-o", str(first), *FLASH, *extra]) == 0
    assert main(["run", str(first / "scenario.yaml"), "-o", str(second), *FLASH[:2]]) == 0
    assert (second / "scenario.yaml").read_bytes() == (first / "scenario.yaml").read_bytes()
    with np.load(first / "logs.npz") as a, np.load(second / "logs.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            assert np.array_equal(a[name], b[name], equal_nan=a[name].dtype.kind == "f"), name
    clocks = ("wall_time_s", "real_time_factor")
    s1, s2 = (json.loads((f / "summary.json").read_text(encoding="utf-8")) for f in (first, second))
    assert {k: v for k, v in s1.items() if k not in clocks} == {
        k: v for k, v in s2.items() if k not in clocks}


def _cut_bytes(src, dst, fraction):
    data = src.read_bytes()
    dst.write_bytes(data[:int(len(data) * fraction)])
    return dst


def _replace_first(src, dst, old, new):
    text = src.read_text(encoding="ascii")
    assert old in text
    dst.write_text(text.replace(old, new, 1), encoding="ascii")
    return dst


REAL_SKY = ["--set", "launch.epoch_utc=2021-04-28T19:30:42Z", "--set", "gps.enabled=true"]
"""The reference flown on the day of the repository's broadcast and precise products."""
_SP3 = "COD0MGXFIN_20211180000_01D_05M_ORB.SP3"
_CLK = "COD0MGXFIN_20211180000_01D_30S_CLK.CLK"


def _gnss_case(kind, tmp_path):
    """(extra arguments, field, words of the problem) of a bad GNSS product file."""
    from conftest import GNSS_COPY as G

    precise = [f"gps.ephemeris_file={G / 'brdc1180.21n'}", f"gps.precise_orbit_file={G / _SP3}",
               f"gps.precise_clock_file={G / _CLK}"]

    def sets(*items):
        return [a for item in items for a in ("--set", item)]
    if kind == "rinex truncated":
        bad = _cut_bytes(G / "brdc1180.21n", tmp_path / "cut.21n", 0.5013)
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "file ends inside"
    if kind == "rinex corrupt":
        bad = _replace_first(G / "brdc1180.21n", tmp_path / "bad.21n", "0.992741296068D-02",
                             "0.99274129X068D-02")
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "cannot read e"
    if kind == "rinex NaN":
        bad = _replace_first(G / "brdc1180.21n", tmp_path / "nan.21n", "0.992741296068D-02",
                             "               NaN")
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "not a finite number"
    if kind == "rinex eccentricity":
        bad = _replace_first(G / "brdc1180.21n", tmp_path / "e.21n", "0.992741296068D-02",
                             "0.150000000000D+01")
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "PRN 25, the record"
    if kind == "rinex of another day":
        return (sets(f"gps.ephemeris_file={G / 'brdc1820.10n'}"), "gps.ephemeris_file",
                "2010-07-01 00:00 to 2010-07-01 23:59 GPST")
    if kind == "sem truncated":
        bad = _cut_bytes(G / "sem387.txt", tmp_path / "cut.sem", 0.5)
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "SEM records"
    if kind == "yuma corrupt":
        bad = _replace_first(G / "yuma377.txt", tmp_path / "bad.yuma", "Eccentricity:",
                             "Eccentricity: x")
        return sets(f"gps.ephemeris_file={bad}"), "gps.ephemeris_file", "cannot read e"
    if kind == "sp3 corrupt":
        bad = _replace_first(G / _SP3, tmp_path / "bad.sp3", "PG05", "PG05garbage!")
        return (sets(*precise, f"gps.precise_orbit_file={bad}"), "gps.precise_orbit_file",
                "cannot read")  # read at load time: the error is the override's
    if kind == "clk truncated":
        bad = _cut_bytes(G / _CLK, tmp_path / "cut.clk", 0.5007)
        return (sets(*precise, f"gps.precise_clock_file={bad}"), "gps.precise_clock_file",
                "cannot read the clock record")
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["rinex truncated", "rinex corrupt", "rinex NaN",
                                  "rinex eccentricity", "rinex of another day", "sem truncated",
                                  "yuma corrupt", "sp3 corrupt", "clk truncated"])
def test_run_bad_gnss_product_is_one_line(tmp_path, capsys, kind):
    """A corrupt, truncated or wrong-day GPS product (or NaN in it) gave a traceback (or ran
    silently): one line naming the scenario file, the field and the product's problem."""
    extra, field, problem = _gnss_case(kind, tmp_path)
    out = tmp_path / "results"
    rc = main(["run", str(REFERENCE), "-o", str(out), *FLASH, *REAL_SKY, *extra])
    # the precise products are read by the loader: the error names the --set that gave them
    source = (f"--set {extra[-1]}" if field.startswith("gps.precise") else REFERENCE)
    line = check_bad_input(capsys, rc, source, f"{field}: ", out)
    assert problem in line, line


def test_diagram_bad_gnss_product_is_one_line(tmp_path, capsys):
    extra, field, problem = _gnss_case("rinex NaN", tmp_path)
    out = tmp_path / "figures" / "graph.dot"
    rc = main(["diagram", str(REFERENCE), "-o", str(out), *REAL_SKY, *extra])
    assert problem in check_bad_input(capsys, rc, REFERENCE, f"{field}: ", out.parent)
