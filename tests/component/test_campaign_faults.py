"""A campaign under faults: a worker killed mid-run, the campaign's process killed (SIGKILL) or
interrupted (Ctrl-C, SIGTERM), a full disk. After each, the workers are gone, no file is
corrupt, and a rerun (resume) holds each seed exactly once with the aggregates of an
undisturbed campaign of the same seeds.

The pool's tests run plain tasks (no flight: fast); the campaign's fly a cheap scenario (5 s,
the kinematic plant) and are marked slow: their workers start pydrake. The faults are ordered
through files in a folder named by ``LVNAV_TEST_FAULTS``, which the workers inherit."""

import errno
import importlib.util
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REFERENCE, REPO

from lvnav import montecarlo as mc
from lvnav.cli import main
from lvnav.scenario import load_scenario

HERE = Path(__file__).resolve().parent
FAULTS = ["simulation.end_time_s=5", "dispersions.enabled=true"]
SEEDS = [1, 2, 3, 4]
FAULT_ENV = "LVNAV_TEST_FAULTS"
REDUCER = "test_campaign_faults:fault_reducer"


# ---------------------------------------------------------------------------------------------
# What the workers run (module level, so that they pickle to spawned workers)
# ---------------------------------------------------------------------------------------------


def _orders() -> Path | None:
    """The fault orders' folder, in a worker only (never in the test's own process)."""
    folder = os.environ.get(FAULT_ENV)
    if folder and multiprocessing.parent_process() is not None:
        return Path(folder)
    return None


def _obey(orders: Path, key: str) -> None:
    """``kill_<key>``: SIGKILL this worker, once (the order is removed first);
    ``killalways_<key>``: every time; ``hang_<key>``: write ``started_<key>`` (this pid) and
    sleep."""
    once = orders / f"kill_{key}"
    if once.exists():
        once.unlink()
        os.kill(os.getpid(), signal.SIGKILL)
    if (orders / f"killalways_{key}").exists():
        os.kill(os.getpid(), signal.SIGKILL)
    if (orders / f"hang_{key}").exists():
        (orders / f"started_{key}").write_text(str(os.getpid()))
        time.sleep(60)


def fault_reducer(result):
    """The default reducer, after the faults ordered for the run's seed."""
    orders = _orders()
    if orders is not None:
        _obey(orders, str(result.scenario.seed))
    return mc.default_reducer(result)


def task(key: str, seconds: float = 0.0):
    """A plain task for the pool: the faults ordered for ``key``, a nap, then its answer."""
    orders = _orders()
    if orders is not None:
        _obey(orders, key)
    time.sleep(seconds)
    return key, os.getpid()


# ---------------------------------------------------------------------------------------------
# Processes
# ---------------------------------------------------------------------------------------------


# the benchmark's process probes (Linux /proc), one copy of them
_spec = importlib.util.spec_from_file_location(
    "campaign_interrupt", REPO / "benchmarks" / "campaign_interrupt.py")
_bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_bench)
children = _bench.children  # the child processes of a pid
alive = _bench.alive  # the process exists and is not a zombie


def wait_until(condition, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"not within {timeout_s} s: {what}")


def gone_within(pids, timeout_s: float) -> set[int]:
    """The processes of ``pids`` still alive after ``timeout_s`` (and kills them: the test
    started them)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.05)
    left = {p for p in pids if alive(p)}
    for p in left:
        os.kill(p, signal.SIGKILL)
    return left


@pytest.fixture(autouse=True)
def no_process_left():
    """Kill the worker processes a failed test leaves (they would fail the next tests)."""
    yield
    for process in multiprocessing.active_children():
        process.kill()
        process.join()


@pytest.fixture
def orders(tmp_path, monkeypatch):
    folder = tmp_path / "orders"
    folder.mkdir()
    monkeypatch.setenv(FAULT_ENV, str(folder))
    return folder


def child_env() -> dict:
    """A child's environment: this session's, with the tests' modules importable."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(HERE), str(HERE.parent),
                                         *filter(None, [env.get("PYTHONPATH")])])
    return env


# ---------------------------------------------------------------------------------------------
# The pool (plain tasks, fast)
# ---------------------------------------------------------------------------------------------


@pytest.mark.slow  # each worker imports pydrake: 5 s or more on a loaded machine
def test_a_killed_worker_loses_only_its_own_task(orders):
    """A worker killed mid-task fails that task's future alone (WorkerLost, with the signal);
    the other worker's task in flight and the tasks queued complete, on a new worker."""
    (orders / "hang_b").touch()
    pool = mc.process_pool(2)
    try:
        first = [pool.submit(task, "a", 1.5), pool.submit(task, "b")]
        queued = [pool.submit(task, k) for k in "cde"]
        pid = int(wait_until(lambda: (orders / "started_b").exists()
                             and (orders / "started_b").read_text(), 30, "task b started"))
        (orders / "hang_b").unlink()
        os.kill(pid, signal.SIGKILL)
        assert first[0].result(timeout=30)[0] == "a"
        with pytest.raises(mc.WorkerLost, match="worker killed by signal 9"):
            first[1].result(timeout=30)
        answers = [f.result(timeout=30) for f in queued]
        assert [k for k, _ in answers] == list("cde")
        assert pid not in {p for _, p in answers}
        again = pool.submit(task, "b").result(timeout=30)  # the order is gone: it runs
        assert again[0] == "b"
    finally:
        pool.terminate()


PARENT = """
import sys, time
from lvnav import montecarlo as mc
from lvnav.cli import main
import test_campaign_faults as t
if __name__ == "__main__":
    pool = mc.process_pool(2)
    futures = [pool.submit(t.task, key) for key in ("x", "y", "z")]
    time.sleep(120)
"""


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_the_workers_die_with_their_parent(orders, tmp_path, how):
    """The process that started a pool killed (SIGKILL: no clean-up of its own at all) or
    terminated while its workers compute: the workers and the resource tracker end too."""
    for key in "xyz":
        (orders / f"hang_{key}").touch()
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    parent = subprocess.Popen([sys.executable, str(script)], env=child_env())
    try:
        wait_until(lambda: len(list(orders.glob("started_*"))) == 2, 60, "2 tasks started")
        workers = {int(p.read_text()) for p in orders.glob("started_*")}
        family = children(parent.pid)
        assert workers <= family and len(family) == 3  # and the resource tracker
        parent.send_signal(how)
        parent.wait(10)
        assert gone_within(family, 3.0) == set()
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


# ---------------------------------------------------------------------------------------------
# What a campaign imports, and what it resumes
# ---------------------------------------------------------------------------------------------


class CannedExecutor:
    """Answers every run at once with a record of no flight (the summary after the runs then
    has nothing to aggregate, but still runs its code); calls ``on_submit`` first."""

    def __init__(self, on_submit=lambda: None):
        self.on_submit = on_submit

    def submit(self, fn, scenario, seed, reducer):
        self.on_submit()
        fut = mc.Future()
        fut.set_result({"seed": seed, "reducer": mc.reducer_name(reducer), "status": "ok",
                        "wall_time_s": 0.1, "summary": {}, "series": None})
        return fut


class NoNewLvnavModules:
    """An import finder that refuses every module of lvnav not imported yet: the checkout
    edited (or a branch switched) while a campaign runs."""

    def find_spec(self, name, path=None, target=None):
        if name == "lvnav" or name.startswith("lvnav."):
            raise ImportError(f"{name}: the checkout changed under the campaign")
        return None


def test_the_summary_after_the_runs_imports_nothing_new(tmp_path, monkeypatch):
    """What the campaign's summary needs is imported before the runs start: imports of lvnav
    modules that fail from the first run on do not fail the summary written after the
    last."""
    short = load_scenario(REFERENCE, FAULTS)
    for name in ("lvnav.simulation", "lvnav.analysis.consistency"):  # as in a fresh process
        monkeypatch.delitem(sys.modules, name, raising=False)
        parent, _, attr = name.rpartition(".")
        monkeypatch.delattr(sys.modules[parent], attr, raising=False)
    blocker = NoNewLvnavModules()

    def checkout_changes():
        if blocker not in sys.meta_path:
            sys.meta_path.insert(0, blocker)

    try:
        res = mc.run_campaign(short, [1, 2], tmp_path / "c",
                              executor=CannedExecutor(checkout_changes))
    finally:
        if blocker in sys.meta_path:
            sys.meta_path.remove(blocker)
    assert res.done == [1, 2]
    assert json.loads((tmp_path / "c" / "campaign.json").read_text())["done"] == 2


def test_a_campaign_resumes_across_a_new_schema_field(tmp_path):
    """A field the schema gained since a folder was written (absent from its scenario.yaml,
    at its default in the scenario resumed) does not stop the campaign from resuming; a
    field set otherwise than the default does, and a scenario.yaml that no longer loads is
    refused in one clear message."""
    import yaml

    short = load_scenario(REFERENCE, FAULTS)
    folder = tmp_path / "old"
    mc.run_campaign(short, [], folder)
    scenario_file = folder / mc.SCENARIO_FILE
    data = yaml.safe_load(scenario_file.read_text())
    del data["simulation"]["integrator"]  # as written before the schema had the field
    del data["gps"]["solution"]
    scenario_file.write_text(yaml.safe_dump(data, sort_keys=False))
    assert mc.run_campaign(short, [], folder).seeds == []

    changed = load_scenario(REFERENCE, FAULTS + ["simulation.integrator=runge_kutta5"])
    with pytest.raises(mc.CampaignError, match="another scenario"):
        mc.run_campaign(changed, [], folder)

    data["simulation"]["retired_field"] = 1  # a field the schema has since lost
    scenario_file.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(mc.CampaignError, match="no longer loads.*retired_field"):
        mc.run_campaign(short, [], folder)


def test_a_campaign_removes_the_temporary_files_a_kill_left(tmp_path):
    short = load_scenario(REFERENCE, FAULTS)
    folder = tmp_path / "c"
    mc.run_campaign(short, [], folder)
    left = [folder / "runs" / ".seed_000003.json.k2j4x.tmp", folder / ".campaign.json.a1.tmp"]
    for path in left:
        path.write_text('{"seed": 3, "summ')  # cut short by the kill
    keep = folder / "runs" / "notes.txt"
    keep.write_text("mine")
    mc.run_campaign(short, [], folder)
    assert not any(p.exists() for p in left) and keep.read_text() == "mine"


# ---------------------------------------------------------------------------------------------
# Campaigns under faults (real flights, cheap: slow all the same, the workers start pydrake)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cheap():
    return load_scenario(REFERENCE, FAULTS)


@pytest.fixture(scope="module")
def undisturbed(cheap, tmp_path_factory):
    """campaign.json of the seeds run one after another in this process, undisturbed."""
    folder = tmp_path_factory.mktemp("undisturbed")
    mc.run_campaign(cheap, SEEDS, folder, workers=0, reducer=REDUCER)
    return json.loads((folder / mc.CAMPAIGN_FILE).read_text())


def on_disk(folder: Path) -> list[int]:
    """The seeds of the finished runs' records in ``folder``."""
    return sorted(int(p.name[5:11]) for p in (folder / mc.RUNS_FOLDER).glob("seed_*.json")
                  if not p.name.endswith(".failed.json"))


def assert_whole(folder: Path, undisturbed: dict) -> None:
    """Each seed exactly once (none lost, none twice), every file parses (none corrupt, no
    temporary left), and the aggregates are the undisturbed campaign's."""
    names = sorted(p.name for p in (folder / mc.RUNS_FOLDER).iterdir())
    assert names == [mc.run_path(folder, s).name for s in SEEDS]
    for path in folder.rglob("*"):
        assert not path.name.endswith(".tmp")
        if path.suffix == ".json":
            json.loads(path.read_text())
    meta = json.loads((folder / mc.CAMPAIGN_FILE).read_text())
    assert meta["seeds"] == SEEDS
    assert (meta["done"], meta["failed"], meta["missing"]) == (len(SEEDS), 0, 0)
    assert meta["statistics"] == undisturbed["statistics"]
    assert meta["consistency"] == undisturbed["consistency"]
    assert meta["statistics"]["max_dynamic_pressure_kPa"]["n"] == len(SEEDS)


@pytest.mark.slow
def test_a_worker_killed_mid_run_loses_that_run_alone(cheap, undisturbed, orders, tmp_path):
    """Seed 2 kills its worker once: the other worker's run goes on, seed 2 runs again and
    completes. Seed 3 kills its worker every time: it is recorded as failed, with the reason.
    A rerun that retries the failure (the fault gone) completes the campaign."""
    (orders / "kill_2").touch()
    (orders / "killalways_3").touch()
    folder = tmp_path / "c"
    res = mc.run_campaign(cheap, SEEDS, folder, workers=2, reducer=REDUCER)
    assert res.done == [1, 2, 4] and res.failed == [3] and res.missing == []
    assert res.ran == SEEDS
    failure = json.loads(mc.run_path(folder, 3, failed=True).read_text())
    assert failure["status"] == "failed" and failure["error"] == "worker killed by signal 9 twice"
    meta = json.loads((folder / mc.CAMPAIGN_FILE).read_text())
    assert meta["worker_deaths"] == {"2": "worker killed by signal 9",
                                     "3": "worker killed by signal 9"}
    assert (meta["failed_seeds"], meta["lost"]) == ([3], {})
    assert multiprocessing.active_children() == []

    (orders / "killalways_3").unlink()
    again = mc.run_campaign(cheap, SEEDS, folder, workers=2, reducer=REDUCER, retry_failed=True)
    assert again.ran == [3]
    assert_whole(folder, undisturbed)


def cli_args(folder: Path, *extra) -> list[str]:
    args = ["montecarlo", str(REFERENCE), "-o", str(folder), "--runs", str(len(SEEDS)),
            "--first-seed", str(SEEDS[0]), "--reducer", REDUCER]
    for item in FAULTS:
        args += ["--set", item]
    return args + list(extra)


@pytest.mark.slow
def test_a_full_disk_stops_the_campaign_and_a_rerun_completes_it(cheap, undisturbed, orders,
                                                                 tmp_path, monkeypatch, capsys):
    """The second run record meets a full disk (ENOSPC, half written): the campaign stops at
    once in one line (status 1), its workers gone (seed 4's, hanging, included), the record
    before it kept; the rerun completes the campaign."""
    from lvnav.results import atomic_path

    (orders / "hang_4").touch()
    real = mc.write_json
    records = []

    def full_disk(path, data):
        if Path(path).parent.name == mc.RUNS_FOLDER:
            records.append(path)
            if len(records) == 2:
                with atomic_path(path) as tmp:
                    tmp.write_text(json.dumps(data)[:100])
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp))
        real(path, data)

    monkeypatch.setattr(mc, "write_json", full_disk)
    folder = tmp_path / "c"
    assert main(cli_args(folder, "--workers", "2", "--quiet")) == 1
    assert multiprocessing.active_children() == []
    err = capsys.readouterr().err
    assert err.startswith("lvnav: error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert "No space left on device" in err and "1 finished run(s) kept" in err
    assert "run the same command again to resume" in err
    kept = on_disk(folder)
    assert len(kept) == 1 and not list(folder.rglob("*.tmp"))

    monkeypatch.setattr(mc, "write_json", real)
    (orders / "hang_4").unlink()
    res = mc.run_campaign(cheap, SEEDS, folder, workers=2, reducer=REDUCER)
    assert res.ran == [s for s in SEEDS if s not in kept]
    assert_whole(folder, undisturbed)


WRAPPER = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
           "from lvnav.cli import main; sys.exit(main())")
"""``lvnav``, with Python's own SIGINT handler even if this session was started with SIGINT
ignored (a background job of a shell without job control), as at a terminal."""


@pytest.mark.slow
@pytest.mark.parametrize("how, status", [(signal.SIGKILL, -signal.SIGKILL),
                                         (signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_campaign_killed_or_interrupted_keeps_its_runs(cheap, undisturbed, orders, tmp_path,
                                                         how, status):
    """``lvnav montecarlo`` killed (SIGKILL), interrupted (Ctrl-C: SIGINT) or terminated while
    seed 3 runs and the others are done: its workers and resource tracker end with it, the
    finished runs are kept; SIGINT and SIGTERM end it within seconds in one line (status 130,
    143). A rerun runs seed 3 alone and completes the campaign."""
    (orders / "hang_3").touch()
    folder = tmp_path / "c"
    cli = subprocess.Popen([sys.executable, "-c", WRAPPER, *cli_args(folder, "--workers", "2",
                                                                     "--quiet")],
                           env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    family: set[int] = set()
    try:
        wait_until(lambda: (orders / "started_3").exists()
                   and on_disk(folder) == [1, 2, 4], 180, "seeds 1, 2, 4 done")
        family = children(cli.pid)
        assert len(family) == 3  # the 2 workers and the resource tracker
        sent = time.monotonic()
        cli.send_signal(how)
        cli.wait(timeout=30)
        took = time.monotonic() - sent
    finally:
        if cli.poll() is None:
            cli.kill()
        left = gone_within(family, 3.0)  # (killed if not: they hold its stderr open)
        _, err = cli.communicate()
    assert cli.returncode == status
    assert left == set()
    if how != signal.SIGKILL:
        assert took < 10.0, took  # measured: well under a second (benchmarks/)
        assert err.startswith("lvnav: error: ") and err.count("\n") == 1, err
        assert "interrupted" in err and "3 finished run(s) kept" in err
    assert on_disk(folder) == [1, 2, 4]

    (orders / "hang_3").unlink()
    res = mc.run_campaign(cheap, SEEDS, folder, workers=0, reducer=REDUCER)
    assert res.ran == [3]
    assert_whole(folder, undisturbed)
