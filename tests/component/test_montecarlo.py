"""Monte Carlo campaigns: parallel runs equal serial ones, one file per seed, resume without
running anything twice, failed runs recorded, any executor, and ``lvnav montecarlo``."""

import json
import math
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import pytest
from conftest import REFERENCE

from lvnav import montecarlo as mc
from lvnav.cli import main
from lvnav.scenario import load_scenario

SHORT = ["simulation.end_time_s=20", "dispersions.enabled=true"]
SEEDS = [1, 2, 3]


def failing_reducer(result):
    """Module-level, so it pickles to spawned workers: seed 2 raises."""
    if result.scenario.seed == 2:
        raise RuntimeError("reducer refuses seed 2")
    return mc.default_reducer(result)


def untimed(record: dict) -> dict:
    """A run record without its wall times (all that may differ between two runs of a seed)."""
    r = json.loads(json.dumps(record))
    r.pop("wall_time_s")
    r.pop("status", None)
    r["summary"].pop("wall_time_s")
    r["summary"].pop("real_time_factor")
    return r


class Recorder:
    def __init__(self):
        self.calls = []

    def __call__(self, done, total):
        self.calls.append((done, total))


class CountingExecutor:
    """The executor interface in its smallest form: submit(fn, *args) -> future with result()
    and add_done_callback(); runs on a thread pool and counts what it was given."""

    def __init__(self, pool, lose=()):
        self.pool, self.lose, self.seeds = pool, set(lose), []

    def submit(self, fn, *args):
        seed = args[1]
        self.seeds.append(seed)
        if seed in self.lose:  # as a worker that died would: no result, no record
            fut = Future()
            fut.set_exception(BrokenProcessPool("worker died"))
            return fut
        return self.pool.submit(fn, *args)


@pytest.fixture(scope="module")
def short():
    return load_scenario(REFERENCE, SHORT)


@pytest.fixture(scope="module")
def serial(short):
    """Reference: the seeds run one after another in this process."""
    return {s: mc.run_one(short, s) for s in SEEDS}


def test_run_one_is_fixed_by_its_seed(short, serial):
    assert short.seed == 1  # run_one works on a copy
    r = serial[2]
    assert r["seed"] == 2 and r["summary"]["seed"] == 2
    assert r["reducer"] == "lvnav.montecarlo:default_reducer"
    assert r["wall_time_s"] > 0
    assert r["summary"]["sim_time_s"] == pytest.approx(20.0)
    assert untimed(mc.run_one(short, 2)) == untimed(r)
    # dispersions are on: different seeds fly differently
    finals = {json.dumps(serial[s]["summary"]["final_state"]) for s in SEEDS}
    assert len(finals) == len(SEEDS)


@pytest.mark.slow
def test_process_pool_campaign_equals_serial_and_resumes(short, serial, tmp_path):
    folder = tmp_path / "campaign"
    progress = Recorder()
    res = mc.run_campaign(short, [3, 1, 2], folder, workers=2, progress=progress)

    assert sorted(p.name for p in (folder / "runs").iterdir()) == [
        "seed_000001.json", "seed_000002.json", "seed_000003.json"]
    assert load_scenario(folder / "scenario.yaml") == short
    assert res.seeds == SEEDS and res.done == SEEDS and res.ran == SEEDS
    assert res.failed == [] and res.missing == []
    assert progress.calls == [(0, 3), (1, 3), (2, 3), (3, 3)]
    # bitwise equal to the serial runs, once the wall times are set aside
    for record in res.results:
        assert untimed(record) == untimed(serial[record["seed"]])
    on_disk = json.loads(mc.run_path(folder, 2).read_text())
    assert untimed(on_disk) == untimed(serial[2])

    meta = json.loads((folder / "campaign.json").read_text())
    assert meta["seeds"] == SEEDS
    assert (meta["runs"], meta["done"], meta["failed"], meta["missing"]) == (3, 3, 0, 0)
    q = [serial[s]["summary"]["max_dynamic_pressure_kPa"] for s in SEEDS]
    st = meta["statistics"]["max_dynamic_pressure_kPa"]
    assert st["n"] == 3 and st["median"] == sorted(q)[1]
    assert st["min"] == min(q) and st["max"] == max(q)

    # a second call runs nothing and rewrites no run file
    mtimes = {p.name: p.stat().st_mtime_ns for p in (folder / "runs").iterdir()}
    progress = Recorder()
    again = mc.run_campaign(short, SEEDS, folder, workers=2, progress=progress)
    assert progress.calls == [(3, 3)] and again.ran == []
    assert {p.name: p.stat().st_mtime_ns for p in (folder / "runs").iterdir()} == mtimes
    assert [untimed(r) for r in again.results] == [untimed(r) for r in res.results]

    loaded = mc.load_campaign(folder)
    assert loaded.seeds == SEEDS and loaded.results == again.results

    # extending the campaign, through an executor passed in, runs only the new seed
    with ThreadPoolExecutor(2) as pool:
        ex = CountingExecutor(pool)
        more = mc.run_campaign(short, [1, 2, 3, 4], folder, executor=ex)
    assert ex.seeds == [4] and more.ran == [4] and more.done == [1, 2, 3, 4]
    assert untimed(more.results[3]) == untimed(mc.run_one(short, 4))


@pytest.mark.slow
def test_a_run_that_raises_is_recorded_and_the_others_complete(short, serial, tmp_path):
    folder = tmp_path / "failing"
    progress = Recorder()
    res = mc.run_campaign(short, SEEDS, folder, workers=2, reducer=failing_reducer,
                          progress=progress)
    assert res.done == [1, 3] and res.failed == [2] and res.missing == []
    assert progress.calls[-1] == (3, 3)
    assert not mc.run_path(folder, 2).exists()
    failure = json.loads(mc.run_path(folder, 2, failed=True).read_text())
    assert failure["seed"] == 2 and failure["status"] == "failed"
    assert failure["error"] == "RuntimeError: reducer refuses seed 2"
    assert "failing_reducer" in failure["traceback"]
    for record in res.results:
        assert untimed(record)["summary"] == untimed(serial[record["seed"]])["summary"]
    meta = json.loads((folder / "campaign.json").read_text())
    assert (meta["done"], meta["failed"], meta["failed_seeds"]) == (2, 1, [2])

    # a failure stands on resume (runs are deterministic) unless asked to retry
    assert mc.run_campaign(short, SEEDS, folder, workers=0, reducer=failing_reducer).ran == []
    retried = mc.run_campaign(short, SEEDS, folder, workers=0, reducer=failing_reducer,
                              retry_failed=True)
    assert retried.ran == [2] and retried.failed == [2]
    # the records were made by another reducer: refuse to mix them
    with pytest.raises(mc.CampaignError, match="reduced by"):
        mc.run_campaign(short, SEEDS, folder, workers=0)


@pytest.mark.slow
def test_interrupted_campaign_resumes_without_counting_twice(short, serial, tmp_path):
    folder = tmp_path / "interrupted"

    def crash(done, total):
        if done == 1:
            raise KeyboardInterrupt

    with ThreadPoolExecutor(1) as pool, pytest.raises(KeyboardInterrupt):
        mc.run_campaign(short, SEEDS, folder, executor=CountingExecutor(pool), progress=crash)
    kept = mc.load_campaign(folder)
    assert len(kept.done) == 1 and kept.failed == []
    assert [p.name for p in (folder / "runs").glob("seed_*")] == [
        mc.run_path(folder, kept.done[0]).name]
    assert not (folder / "campaign.json").exists()
    with ThreadPoolExecutor(2) as pool:
        ex = CountingExecutor(pool)
        res = mc.run_campaign(short, SEEDS, folder, executor=ex)
    others = [s for s in SEEDS if s != kept.done[0]]
    assert sorted(ex.seeds) == others and res.ran == others and res.done == SEEDS
    for record in res.results:
        assert untimed(record) == untimed(serial[record["seed"]])


def test_a_lost_run_is_missing_and_run_on_resume(short, tmp_path):
    folder = tmp_path / "lost"
    with ThreadPoolExecutor(2) as pool:
        res = mc.run_campaign(short, [5, 6], folder, executor=CountingExecutor(pool, lose={6}))
        assert res.done == [5] and res.missing == [6] and res.failed == []
        assert not mc.run_path(folder, 6).exists()
        assert not mc.run_path(folder, 6, failed=True).exists()
        meta = json.loads((folder / "campaign.json").read_text())
        assert meta["missing_seeds"] == [6] and "worker died" in meta["lost"]["6"]
        ex = CountingExecutor(pool)
        res = mc.run_campaign(short, [5, 6], folder, executor=ex)
    assert ex.seeds == [6] and res.done == [5, 6] and res.missing == []


def test_bad_campaigns_are_refused_before_running(short, tmp_path):
    for seeds, problem in [([1, 1], "twice"), ([-1], "non-negative"), ([1.5], "integer")]:
        with pytest.raises(mc.CampaignError, match=problem):
            mc.run_campaign(short, seeds, tmp_path / "x")
    with pytest.raises(mc.CampaignError, match="pickle"):
        mc.run_campaign(short, [1], tmp_path / "y", workers=2, reducer=lambda r: {})
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("")
    with pytest.raises(mc.CampaignError, match="must be a folder"):
        mc.run_campaign(short, [1], not_a_folder)
    # a folder of another scenario's campaign
    mc.run_campaign(short, [], tmp_path / "z")
    other = load_scenario(REFERENCE, SHORT + ["simulation.end_time_s=25"])
    with pytest.raises(mc.CampaignError, match="another scenario"):
        mc.run_campaign(other, [1], tmp_path / "z")
    reseeded = load_scenario(REFERENCE, SHORT, seed=7)  # the seed alone does not matter
    assert mc.run_campaign(reseeded, [], tmp_path / "z").seeds == []


def test_reducers_resolve_by_name():
    assert mc.resolve_reducer(None) is mc.default_reducer
    assert mc.resolve_reducer("lvnav.montecarlo:default_reducer") is mc.default_reducer
    assert mc.resolve_reducer("lvnav.montecarlo.default_reducer") is mc.default_reducer
    assert mc.resolve_reducer(failing_reducer) is failing_reducer
    for bad in ["nope", "", "lvnav.nothere:f", "lvnav.montecarlo:nothere",
                "lvnav.montecarlo:RUNS_FOLDER"]:
        with pytest.raises(mc.CampaignError):
            mc.resolve_reducer(bad)


def test_percentiles_and_aggregate():
    assert mc.percentiles(range(101)) == [5.0, 50.0, 95.0]
    assert mc.percentiles([1.0, 3.0], (50,)) == [2.0]
    with pytest.raises(ValueError):
        mc.percentiles([])
    results = [{"seed": s, "summary": {"a": float(s), "b": {"c": 2.0 * s}}} for s in range(1, 6)]
    results.append({"seed": 9, "summary": {"a": 9.0}})  # no "b": left out of b's statistics
    agg = mc.aggregate(results, {"a": lambda s: s["a"], "c": lambda s: s["b"]["c"],
                                 "none": lambda s: s["zzz"]})
    assert agg["a"]["n"] == 6 and agg["a"]["median"] == 3.5 and agg["a"]["max"] == 9.0
    c = agg["c"]
    assert (c["n"], c["median"], c["min"], c["max"], c["mean"]) == (5, 6.0, 2.0, 10.0, 6.0)
    assert c["p05"] == pytest.approx(2.4) and c["p95"] == pytest.approx(9.6)
    assert c["std"] == pytest.approx(math.sqrt(10.0))  # sample standard deviation
    assert agg["none"] == {"n": 0, "median": None, "p05": None, "p95": None, "min": None,
                           "max": None, "mean": None, "std": None}
    assert mc.aggregate(results[:1], {"a": lambda s: s["a"]})["a"]["std"] == 0.0


# ---------------------------------------------------------------------------------------------
# lvnav montecarlo
# ---------------------------------------------------------------------------------------------


def cli_args(out, *extra):
    args = ["montecarlo", str(REFERENCE), "-o", str(out)]
    for item in SHORT:
        args += ["--set", item]
    return args + list(extra)


@pytest.mark.slow
def test_cli_montecarlo(serial, tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(cli_args(out, "--runs", "2", "--workers", "1")) == 0
    captured = capsys.readouterr()
    assert "runs done: 2 / 2" in captured.err.splitlines()
    assert "vv01_lares" in captured.out and "median run" in captured.out
    assert sorted(p.name for p in (out / "runs").iterdir()) == [
        "seed_000001.json", "seed_000002.json"]  # from the scenario's seed, 1
    for s in (1, 2):
        assert untimed(json.loads(mc.run_path(out, s).read_text())) == untimed(serial[s])
    assert json.loads((out / "campaign.json").read_text())["done"] == 2

    assert main(cli_args(out, "--runs", "2", "--first-seed", "3", "--workers", "0")) == 0
    captured = capsys.readouterr()
    assert untimed(json.loads(mc.run_path(out, 3).read_text())) == untimed(serial[3])

    rc = main(cli_args(out, "--runs", "3", "--workers", "0", "--reducer",
                       "test_montecarlo:failing_reducer", "-o", str(tmp_path / "f")))
    captured = capsys.readouterr()
    assert rc == 1 and "1 run(s) failed (seeds 2;" in captured.err


@pytest.mark.parametrize("extra, problem", [
    (["--runs", "0"], "--runs"),
    (["--runs", "2", "--first-seed", "-1"], "--first-seed"),
    (["--runs", "1", "--first-seed", str(2**70)], "must be below 2**63"),  # as run --seed
    (["--runs", "2", "--first-seed", str(2**63 - 1)], "must be below 2**63"),  # the last seed
    (["--runs", "2", "--workers", "-1"], "--workers"),
    (["--runs", "2", "--set", "simulation.nope=1"], "simulation.nope"),
    (["--runs", "2", "--reducer", "no.such:module"], "reducer"),
])
def test_cli_montecarlo_bad_input(tmp_path, capsys, extra, problem):
    out = tmp_path / "mc"
    assert main(cli_args(out, *extra)) == 2
    err = capsys.readouterr().err
    assert err.startswith("lvnav: error: ") and err.count("\n") == 1 and problem in err
    assert "Traceback" not in err and not out.exists()


def test_cli_montecarlo_output_is_a_file(tmp_path, capsys):
    out = tmp_path / "file"
    out.write_text("")
    assert main(cli_args(out, "--runs", "1")) == 2
    err = capsys.readouterr().err
    assert err.startswith("lvnav: error: ") and "must be a folder" in err


# ---------------------------------------------------------------------------------------------
# The ensemble consistency a campaign keeps
# ---------------------------------------------------------------------------------------------

TIGHT = ["simulation.end_time_s=12", "dispersions.enabled=true", "integration=tight"]


@pytest.mark.slow
def test_a_campaign_keeps_the_consistency_series_and_resumes_to_the_same_summary(tmp_path):
    """Two tiny tight runs (12 s): each record keeps its NEES every second after lift-off (1 to
    11 s: the monitor's last sample is 11.5 s) and its NIS per GPS epoch with the dof; the
    campaign's consistency is the ensemble test of those series; the same campaign run at once
    in this process and interrupted then resumed through another executor gives the same
    records and the same consistency, and load_campaign reads them back."""
    from lvnav.analysis.plots import CONSISTENCY_PANELS
    from lvnav.cli import draw_figures

    tight = load_scenario(REFERENCE, TIGHT)
    whole = mc.run_campaign(tight, [1, 2], tmp_path / "whole", workers=0)
    record = json.loads(mc.run_path(tmp_path / "whole", 2).read_text())
    series = record["series"]
    assert series["nees"]["t_s"] == [float(k) for k in range(1, 12)]
    assert all(x > 0.0 for x in series["nees"]["position"] + series["nees"]["velocity"])
    nis = series["nis"]
    assert len(nis["t_s"]) == 12 and nis["t_s"][0] == pytest.approx(0.49)
    assert all(d > 0 and d % 2 == 0 for d in nis["dof"])  # pseudoranges and their rates
    meta = json.loads((tmp_path / "whole" / "campaign.json").read_text())
    c = meta["consistency"]
    assert c["runs"] == 2 and c["nees_position"]["instants"] == 11
    assert c["nees_position"]["runs_min"] == 2 and c["nis"]["instants"] == 12
    for key in ("nees_position", "nees_velocity", "nis"):
        q = c[key]
        assert q["inside"] + q["below"] + q["above"] == pytest.approx(1.0)
    # 12 s end before the Z9 separation: no navigation_error summary, so no time averages
    assert "navigation_error" not in record["summary"] and "time_averaged" not in c
    tests = mc.ensemble_tests(whole.results)
    assert c["nis"] == tests["nis"].summary()

    folder = tmp_path / "resumed"
    mc.run_campaign(tight, [1], folder, workers=0)
    with ThreadPoolExecutor(1) as pool:
        ex = CountingExecutor(pool)
        resumed = mc.run_campaign(tight, [1, 2], folder, executor=ex)
    assert ex.seeds == [2]
    assert [untimed(r) for r in resumed.results] == [untimed(r) for r in whole.results]
    again = json.loads((folder / "campaign.json").read_text())
    assert again["consistency"] == meta["consistency"]
    loaded = mc.load_campaign(folder)
    assert mc.campaign_summary(loaded)["consistency"] == meta["consistency"]

    written = {p.name for p in draw_figures(folder)}
    assert {"campaign.png", "campaign_consistency.png", "campaign_consistency.svg"} <= written
    assert len(CONSISTENCY_PANELS) == 3
