"""Monte Carlo campaigns: many independent runs of one scenario, one seed each (DESIGN section 9).

Diagrams do not pickle, so a campaign ships the :class:`~lvnav.scenario.Scenario` (a plain tree of
dataclasses) and a seed to each worker, and the worker builds and runs the diagram itself
(:func:`run_one`). A run is fully determined by its seed: the same seed gives the same reduced
result in any process, on any machine, under any scheduler.

The campaign folder holds::

    scenario.yaml              the base scenario (its seed field is replaced in every run)
    runs/seed_000123.json      one reduced result per finished run, written as soon as it ends,
                               with the series of its consistency tests (NEES, NIS)
    runs/seed_000124.failed.json   a run that raised: its seed, the exception and its traceback
    campaign.json              written at the end: seeds, counts and aggregate statistics

Every file is written atomically, so a campaign interrupted at any point resumes where it stopped:
on start, a seed whose file exists is not run again, and no run is ever counted twice.

Execution goes through a small interface, so the same campaign runs on a local process pool or on
a Dask cluster with no change: an *executor* is any object with ``submit(fn, *args) -> future``
whose futures have ``result()`` and ``add_done_callback(fn)``. ``concurrent.futures`` executors
and ``dask.distributed.Client`` both qualify (completion is collected through
``add_done_callback``, which both implement, rather than ``concurrent.futures.as_completed``,
which does not accept Dask futures). The default is a local process pool whose workers are
started with the ``spawn`` method. ``fork`` copies a parent that has imported pydrake (and may
hold its threads) and is unsafe; ``forkserver`` forks from a server that preloads ``__main__``,
which imports pydrake too, and saved only about 0.3 s of worker start-up per campaign when
measured (2 workers, 20 short runs: spawn 2.9-3.5 s, forkserver 2.8-3.1 s), nothing against a
run. ``spawn`` also starts fresh interpreters like Dask's workers and exists on every platform.

The local pool is :class:`WorkerPool`, not ``concurrent.futures.ProcessPoolExecutor``, for the
faults a long campaign meets: a worker that dies (the OOM killer, ``kill -9``) loses only the run
it was doing, which the campaign runs once more (a seed that kills its worker twice is recorded
as failed with the reason), where a ``ProcessPoolExecutor`` breaks as a whole and loses every run
in flight; the workers end with the campaign's process however it ends (``SIGKILL`` included),
where a ``ProcessPoolExecutor``'s outlive it; and Ctrl-C (or ``SIGTERM``, see :mod:`lvnav.cli`)
ends the campaign at once: its workers are killed, the runs they were doing are lost and run
again on resume, every finished run is kept.
"""

from __future__ import annotations

import collections
import contextlib
import copy
import ctypes
import dataclasses
import importlib
import json
import multiprocessing
import os
import pickle
import queue
import re
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing.connection import wait as wait_for
from pathlib import Path

import numpy as np

# What the summary after the runs needs is imported here, before any run (scipy's statistics in
# run_campaign: importing lvnav.montecarlo loads no scipy): a checkout edited (or updated) while
# a long campaign runs must not fail its summary with an ImportError.
from lvnav.analysis.consistency import campaign_tests
from lvnav.results import write_json, write_text
from lvnav.scenario import Scenario, ScenarioError, load_scenario_text, to_yaml
from lvnav.simulation import consistency_series, nees_check, run, summary

START_METHOD = "spawn"  # of the default pool's workers: see the module docstring
RUNS_FOLDER = "runs"
SCENARIO_FILE = "scenario.yaml"
CAMPAIGN_FILE = "campaign.json"
_RUN_FILE = re.compile(r"^seed_(\d+)(\.failed)?\.json$")
_TEMPORARY = re.compile(r"^\.(seed_\d+(\.failed)?\.json|campaign\.json|scenario\.yaml)\..+\.tmp$")
"""The temporary files of :func:`lvnav.results.atomic_path` that a killed campaign can leave."""

Reducer = Callable[[object], dict]
Field = Callable[[dict], float]


class CampaignError(ValueError):
    """A campaign that cannot start: bad seeds, a reducer that does not resolve, or a folder that
    holds another scenario's campaign."""


# ---------------------------------------------------------------------------------------------
# One run
# ---------------------------------------------------------------------------------------------


def default_reducer(result) -> dict:
    """The run's summary (:func:`lvnav.simulation.summary`), what ``lvnav run`` writes."""
    return summary(result)


def reducer_name(reducer: Reducer) -> str:
    """``module:qualname`` of a module-level function, as :func:`resolve_reducer` reads it."""
    return f"{reducer.__module__}:{reducer.__qualname__}"


def resolve_reducer(reducer: Reducer | str | None) -> Reducer:
    """A reducer from a function or its dotted name (``pkg.mod:func`` or ``pkg.mod.func``)."""
    if reducer is None:
        return default_reducer
    if callable(reducer):
        return reducer
    if not isinstance(reducer, str) or not reducer.strip():
        raise CampaignError(f"a reducer is a function or its dotted name, not {reducer!r}")
    text = reducer.strip()
    module_name, sep, attr = text.partition(":")
    if not sep:
        module_name, _, attr = text.rpartition(".")
    if not module_name or not attr:
        raise CampaignError(f"reducer {text!r}: write it as package.module:function")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as e:
        raise CampaignError(f"reducer {text!r}: cannot import {module_name!r} ({e})") from None
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise CampaignError(f"reducer {text!r}: {module_name!r} has no {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise CampaignError(f"reducer {text!r} is not a function")
    return obj


def run_one(scenario: Scenario, seed: int, reducer: Reducer = default_reducer) -> dict:
    """Run ``scenario`` with ``seed`` (on a copy) and reduce the result.

    Returns:
        ``{"seed", "reducer", "wall_time_s", "summary", "series"}``: ``summary`` is what the
        reducer returned (a JSON-able dict), ``wall_time_s`` the time to build, simulate and
        reduce, ``series`` what the campaign's consistency tests need of the run whatever the
        reducer (:func:`lvnav.simulation.consistency_series`: the NEES every second and the NIS
        per GPS epoch over the ascent, as lists).
    """
    wall0 = time.perf_counter()
    s = copy.deepcopy(scenario)
    s.seed = int(seed)
    result = run(s)
    reduced = reducer(result)
    series = consistency_series(result)
    return {"seed": int(seed), "reducer": reducer_name(reducer),
            "wall_time_s": time.perf_counter() - wall0, "summary": reduced, "series": series}


def _task(scenario: Scenario, seed: int, reducer: Reducer) -> dict:
    """What a worker runs: :func:`run_one`, with an exception turned into a failure record so
    that a run that raises never looks like an executor failure (a lost worker)."""
    wall0 = time.perf_counter()
    try:
        record = run_one(scenario, seed, reducer)
        json.dumps(record)  # a reducer that returns something JSON cannot hold fails here
        record["status"] = "ok"
        return record
    except Exception as e:
        return {"seed": int(seed), "reducer": reducer_name(reducer), "status": "failed",
                "wall_time_s": time.perf_counter() - wall0,
                "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}


def _killed_twice(seed: int, reducer: str, first: str, second: str, wall_time_s: float) -> dict:
    """The failure record of a seed whose run killed its worker twice (say, out of memory)."""
    why = f"{first} twice" if first == second else f"{first}, then {second}"
    return {"seed": int(seed), "reducer": reducer, "status": "failed",
            "wall_time_s": wall_time_s, "error": why, "traceback": ""}


# ---------------------------------------------------------------------------------------------
# Statistics
# ---------------------------------------------------------------------------------------------


def percentiles(values: Iterable[float], q: Sequence[float] = (5, 50, 95)) -> list[float]:
    """Percentiles of ``values`` (linear interpolation between order statistics)."""
    v = np.asarray(list(values), dtype=float)
    if v.size == 0:
        raise ValueError("percentiles of no values")
    return [float(x) for x in np.percentile(v, list(q))]


def statistics(values: Iterable[float]) -> dict:
    """``{"n", "median", "p05", "p95", "min", "max", "mean", "std"}``; std is the sample standard
    deviation (0 for one value); all but ``n`` are None when there are no values."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0, **dict.fromkeys(("median", "p05", "p95", "min", "max", "mean", "std"))}
    p05, median, p95 = percentiles(v, (5, 50, 95))
    return {"n": int(v.size), "median": median, "p05": p05, "p95": p95,
            "min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
            "std": float(v.std(ddof=1)) if v.size > 1 else 0.0}


def aggregate(results: Iterable[dict], fields: dict[str, Field]) -> dict[str, dict]:
    """Statistics of chosen summary fields over a campaign's results.

    Args:
        results: run records (as in :attr:`CampaignResult.results`).
        fields: ``{name: f}`` with ``f(summary) -> float``; a run whose summary lacks the field
            (``f`` raises KeyError, IndexError or TypeError, or returns None) is left out of that
            field's statistics, which count their values in ``n``.
    """
    results = list(results)
    out = {}
    for name, f in fields.items():
        values = []
        for r in results:
            try:
                x = f(r["summary"])
            except (KeyError, IndexError, TypeError):
                continue
            if x is not None:
                values.append(float(x))
        out[name] = statistics(values)
    return out


def _final(key: str) -> Field:
    return lambda s: s["final_state"][key]


def _last_event(key: str) -> Field:
    return lambda s: s["last_event"][key]


def _orbit(key: str) -> Field:
    return lambda s: s["final_orbit"][key]


DEFAULT_FIELDS: dict[str, Field] = {
    "max_dynamic_pressure_kPa": lambda s: s["max_dynamic_pressure_kPa"],
    "final_altitude_km": _final("altitude_km"),
    "final_inertial_speed_m_s": _final("inertial_speed_m_s"),
    "final_mass_kg": _final("mass_kg"),
    "last_event_altitude_km": _last_event("altitude_km"),
    "last_event_inertial_speed_m_s": _last_event("inertial_speed_m_s"),
    "final_perigee_altitude_km": _orbit("perigee_altitude_km"),
    "final_apogee_altitude_km": _orbit("apogee_altitude_km"),
    "final_inclination_deg": _orbit("inclination_deg"),
    # the navigation error at the 3rd stage's terminal point (runs that fly an INS): the norm
    # |dr| of the position error (what the paper's Fig. 9 and its 3.1 km are compared with),
    # the norm of the velocity error and the radial component r_nav - r_true beside |dr|
    "navigation_position_error_m": lambda s: s["navigation_error"]["position_m"],
    "navigation_velocity_error_m_s": lambda s: s["navigation_error"]["velocity_m_s"],
    "navigation_radius_error_m": lambda s: s["navigation_error"]["radius_m"],
    "navigation_radius_error_abs_m": lambda s: abs(s["navigation_error"]["radius_m"]),
    # an integration scheme's time-averaged NEES (3 dof) and mean NIS per dof, for reading:
    # the consistency tests are campaign_summary's "consistency" (ensemble, per instant)
    "navigation_nees_position": lambda s: s["navigation_error"]["nees_position_mean"],
    "navigation_nees_velocity": lambda s: s["navigation_error"]["nees_velocity_mean"],
    "navigation_nis_per_dof": lambda s: s["navigation_error"]["nis_mean"],
}


# ---------------------------------------------------------------------------------------------
# The campaign folder
# ---------------------------------------------------------------------------------------------


@dataclass
class CampaignResult:
    """A campaign's state on disk after :func:`run_campaign` or :func:`load_campaign`."""

    folder: Path
    seeds: list[int]  # the campaign's seeds, ascending
    results: list[dict]  # the finished runs' records, sorted by seed
    failed: list[int]  # seeds whose run raised (records in ``failures``)
    failures: list[dict] = field(default_factory=list)
    missing: list[int] = field(default_factory=list)  # seeds neither done nor failed
    ran: list[int] = field(default_factory=list)  # seeds this call ran (done or failed)
    wall_time_s: float = 0.0  # of this call

    @property
    def done(self) -> list[int]:
        return [r["seed"] for r in self.results]

    def summaries(self) -> list[dict]:
        return [r["summary"] for r in self.results]


def run_path(folder: str | Path, seed: int, failed: bool = False) -> Path:
    """``runs/seed_000123.json`` (or ``.failed.json``) in the campaign folder."""
    suffix = ".failed.json" if failed else ".json"
    return Path(folder) / RUNS_FOLDER / f"seed_{seed:06d}{suffix}"


def seeds_on_disk(folder: str | Path) -> list[int]:
    """The seeds whose run finished in ``folder`` (a ``runs/seed_XXXXXX.json``), by name only."""
    runs = Path(folder) / RUNS_FOLDER
    if not runs.is_dir():
        return []
    return sorted(int(m.group(1)) for m in map(_RUN_FILE.match, os.listdir(runs))
                  if m is not None and not m.group(2))


def _read_runs(folder: Path) -> tuple[dict[int, dict], dict[int, dict]]:
    """The run records on disk: ``(done, failed)`` by seed; a seed that is done is not failed."""
    done: dict[int, dict] = {}
    failed: dict[int, dict] = {}
    runs = folder / RUNS_FOLDER
    if not runs.is_dir():
        return done, failed
    for path in sorted(runs.iterdir()):
        m = _RUN_FILE.match(path.name)
        if m is None:
            continue
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise CampaignError(f"{path}: not a readable run record ({e})") from None
        seed = int(m.group(1))
        if not isinstance(record, dict) or record.get("seed") != seed:
            raise CampaignError(f"{path}: not the record of seed {seed}")
        (failed if m.group(2) else done)[seed] = record
    for seed in done:
        failed.pop(seed, None)
    return done, failed


def _check_same_scenario(scenario_file: Path, scenario: Scenario) -> None:
    """Refuse a folder whose campaign is of another scenario than ``scenario``, the seed aside
    (every run replaces it). The two are compared as loaded, not as text, so that a field the
    schema gained since the folder was written (absent from its ``scenario.yaml``, and at its
    default) does not stop the campaign from resuming; the folder's file is left as it is."""
    try:
        text = scenario_file.read_text(encoding="utf-8")
        held = load_scenario_text(text, str(scenario_file))
    except (OSError, UnicodeDecodeError) as e:
        raise CampaignError(f"{scenario_file}: cannot read the campaign's scenario ({e})") from None
    except ScenarioError as e:
        raise CampaignError(f"{scenario_file.parent}: the campaign's scenario no longer loads "
                            f"({e}); choose another folder") from None
    if dataclasses.replace(held, seed=0) != dataclasses.replace(scenario, seed=0):
        raise CampaignError(f"{scenario_file.parent}: holds a campaign of another scenario (its "
                            f"{SCENARIO_FILE} differs); choose another folder")


def _remove_temporaries(folder: Path) -> None:
    """Remove what a campaign killed while writing a file left (never a record: a record is
    renamed into place whole); one campaign at a time writes to a folder."""
    for where in (folder, folder / RUNS_FOLDER):
        for name in os.listdir(where):
            if _TEMPORARY.match(name):
                with contextlib.suppress(FileNotFoundError):
                    (where / name).unlink()


def _check_seeds(seeds: Iterable[int]) -> list[int]:
    out = []
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int | np.integer):
            raise CampaignError(f"a seed is a non-negative integer, not {s!r}")
        if s < 0:
            raise CampaignError(f"a seed is a non-negative integer, not {s}")
        out.append(int(s))
    if len(set(out)) != len(out):
        dup = sorted({s for s in out if out.count(s) > 1})
        raise CampaignError(f"seeds given twice: {dup[:10]}")
    return sorted(out)


def _result(folder: Path, seeds: list[int], done: dict, failed: dict, ran: list[int],
            wall_time_s: float) -> CampaignResult:
    return CampaignResult(
        folder=folder, seeds=seeds,
        results=[done[s] for s in seeds if s in done],
        failed=[s for s in seeds if s in failed],
        failures=[failed[s] for s in seeds if s in failed],
        missing=[s for s in seeds if s not in done and s not in failed],
        ran=sorted(ran), wall_time_s=wall_time_s)


def load_campaign(folder: str | Path) -> CampaignResult:
    """The campaign in ``folder`` as it is on disk: every run record under ``runs/``, and the
    seeds of ``campaign.json`` when it lists more (those are then ``missing``)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CampaignError(f"{folder}: no such campaign folder")
    done, failed = _read_runs(folder)
    seeds = set(done) | set(failed)
    meta = folder / CAMPAIGN_FILE
    if meta.is_file():
        try:
            seeds |= {int(s) for s in json.loads(meta.read_text(encoding="utf-8"))["seeds"]}
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise CampaignError(f"{meta}: not a readable campaign file ({e})") from None
    return _result(folder, sorted(seeds), done, failed, [], 0.0)


def campaign_summary(result: CampaignResult, fields: dict[str, Field] | None = None,
                     scenario_name: str = "", reducer: str = "") -> dict:
    """What ``campaign.json`` holds."""
    fields = DEFAULT_FIELDS if fields is None else fields
    every = result.results + result.failures
    stats = aggregate(result.results, fields)
    return {
        "scenario": scenario_name,
        "reducer": reducer,
        "seeds": result.seeds,
        "runs": len(result.seeds),
        "done": len(result.results),
        "failed": len(result.failed),
        "missing": len(result.missing),
        "failed_seeds": result.failed,
        "missing_seeds": result.missing,
        "run_wall_time_s": statistics(r["wall_time_s"] for r in every),
        "statistics": stats,
        "consistency": consistency(stats, result.results),
    }


def ensemble_tests(results: Iterable[dict]) -> dict:
    """The ensemble NEES and NIS tests (:func:`lvnav.analysis.consistency.campaign_tests`) of
    the run records that carry a ``series`` (:func:`lvnav.simulation.consistency_series`):
    ``{"nees_position", "nees_velocity", "nis"}`` :class:`~lvnav.analysis.consistency.
    EnsembleTest`, each present when some run has it."""
    return campaign_tests([r["series"] for r in results if r.get("series")])


def consistency(stats: dict, results: Iterable[dict] = ()) -> dict | None:
    """The campaign's consistency (None when no run has a NEES or a NIS).

    - ``nees_position``, ``nees_velocity``, ``nis``: the ensemble tests of Bar-Shalom, Li and
      Kirubarajan (2001, section 5.4.2; :mod:`lvnav.analysis.consistency`): at each instant
      the NEES (or NIS) averaged over the runs against the two-sided 95 % bounds of chi2(N n) /
      N (chi2 of the summed dof / N for the NIS), summarised as the fraction of the instants
      ``inside``, ``below`` and ``above`` the bounds, with the runs per instant
      (``runs_min``, ``runs_max``) and the time span; ``runs``: the runs that kept the series.
    - ``runs_flagged``: per quantity (position, velocity), the seeds of the runs whose own NEES
      leaves its bounds, ``high`` or ``low`` (:func:`lvnav.analysis.consistency.
      run_nees_check`: more than half the run's instants beyond the single-instant chi2(3)
      97.5 % or 2.5 % point; at most 5 % false alarms per flag for a consistent filter).
    - ``time_averaged``, a secondary summary: the mean over the runs of each run's
      time-averaged NEES (for reading only: a time average of correlated samples is not
      chi-square, so it is compared with no bound), and the NIS per degree of freedom pooled
      over every accepted measurement of every run with the 95 % bounds of chi2(total dof) /
      total dof. That bound is honest for the NIS, unlike the NEES: the innovations of a
      consistent filter are white, so their NIS are independent in time as well as across
      runs (Bar-Shalom et al., section 5.4.2, the time-average NIS; the gate's rejections
      bias it low).
    """
    from scipy.stats import chi2

    results = list(results)
    out: dict = {}
    with_series = [r for r in results if r.get("series")]
    tests = ensemble_tests(with_series)
    if tests:
        out["runs"] = len(with_series)
        out["probability"] = next(iter(tests.values())).probability
        for key, test in tests.items():
            out[key] = test.summary()
        flagged: dict = {}
        for r in with_series:
            for quantity, check in nees_check(r["series"]).items():
                if check.get("flag"):
                    flagged.setdefault(quantity, {}).setdefault(check["flag"], []).append(
                        r["seed"])
        out["runs_flagged"] = flagged

    averaged: dict = {}
    for key, name in (("nees_position", "navigation_nees_position"),
                      ("nees_velocity", "navigation_nees_velocity")):
        st = stats.get(name)
        if st and st["n"]:
            averaged[key] = {"mean_over_runs": st["mean"], "runs": st["n"], "dof": 3}
    nis = dof = 0.0
    for r in results:
        ne = (r.get("summary") or {}).get("navigation_error") or {}
        if "nis_mean" in ne and ne.get("nis_dof"):
            nis += ne["nis_mean"] * ne["nis_dof"]
            dof += ne["nis_dof"]
    if dof > 0:
        lo, hi = chi2.ppf(0.025, dof) / dof, chi2.ppf(0.975, dof) / dof
        averaged["nis"] = {"per_dof": nis / dof, "dof": int(dof), "bounds_95": [lo, hi],
                           "inside": bool(lo <= nis / dof <= hi)}
    if averaged:
        out["time_averaged"] = averaged
    return out or None


# ---------------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------------


class SerialExecutor:
    """The smallest executor: runs each submission at once, in this process (``workers=0``)."""

    def submit(self, fn, *args, **kwargs) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as e:  # handed to the future, as executors do
            fut.set_exception(e)
        return fut


def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class WorkerLost(RuntimeError):
    """A task whose worker process ended before it answered; ``reason`` says how ("worker
    killed by signal 9", "worker exited with status 1")."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        return f"worker killed by signal {-exitcode}"
    return f"worker exited with status {exitcode}"


PR_SET_PDEATHSIG = 1  # prctl(2) option (linux/prctl.h)
PARENT_POLL_S = 0.5  # how often a worker's watchdog looks for its parent


def _die_with_parent(parent_pid: int) -> None:
    """Make this worker end when the process that started it ends, however it ends.

    On Linux the kernel kills the worker (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) the moment its
    parent's thread that started it ends; elsewhere, or if that fails, a watchdog thread polls
    the parent's pid and ends the worker within :data:`PARENT_POLL_S` (it runs while the worker
    computes, when its pipe is not read; an idle worker also ends on the pipe's end of file)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent_pid:  # the parent ended before the request took effect
        os._exit(1)

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="lvnav-parent-watchdog", daemon=True).start()


def _worker_main(conn, parent_pid: int) -> None:
    """A :class:`WorkerPool` worker: ``(fn, args)`` from the pipe, ``(True, result)`` or
    ``(False, exception)`` back, until ``None`` or the pipe's end. It ignores SIGINT: Ctrl-C at
    a terminal reaches the whole process group, and ending the campaign is the parent's."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent_pid)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        fn, args = task
        try:
            answer = (True, fn(*args))
        except BaseException as e:  # handed to the future, as executors do
            answer = (False, e)
        try:
            conn.send(answer)
        except OSError:
            return
        except Exception as e:  # the answer does not pickle: say so instead
            conn.send((False, RuntimeError(f"the task's answer does not pickle: {e}")))


@dataclass
class _Worker:
    process: multiprocessing.process.BaseProcess
    conn: object  # the parent's end of the worker's pipe
    task: Future | None = None  # the future of the task it is running


class WorkerPool:
    """The default engine: ``workers`` local processes (started with ``spawn``), with
    ``submit(fn, *args) -> Future`` as ``concurrent.futures`` executors have, that survives the
    faults of long campaigns:

    - a worker that dies fails only the future of the task it was running, with
      :class:`WorkerLost`, and is replaced; the other workers go on;
    - the workers end with the process that started them (:func:`_die_with_parent`);
    - :meth:`terminate` ends the pool at once: its workers killed, what they ran lost.

    Each worker runs one task at a time, fed through its own pipe by a thread of the parent,
    which also watches the workers' process sentinels.
    """

    def __init__(self, workers: int, start_method: str = START_METHOD):
        if workers < 1:
            raise ValueError(f"a pool has 1 worker or more, not {workers}")
        self._context = multiprocessing.get_context(start_method)
        self._size = int(workers)
        self._pending: collections.deque = collections.deque()  # (future, fn, args)
        self._workers: list[_Worker] = []
        self._lock = threading.Lock()
        self._closing = self._killing = False
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_w, False)
        self._thread = threading.Thread(target=self._manage, name="lvnav-worker-pool",
                                        daemon=True)
        self._thread.start()

    def submit(self, fn, *args) -> Future:
        fut: Future = Future()
        with self._lock:
            if self._closing:
                raise RuntimeError("submit to a pool that is shut down")
            self._pending.append((fut, fn, args))
        self._wake()
        return fut

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        """Stop taking tasks; the workers stop once the tasks submitted (those not cancelled
        with ``cancel_futures``) are done."""
        with self._lock:
            self._closing = True
            if cancel_futures:
                self._cancel_pending()
        self._wake()
        if wait:
            self._thread.join()

    def terminate(self, timeout_s: float = 5.0) -> None:
        """End now: the tasks not started are cancelled, the workers killed (the futures of
        their tasks fail with :class:`WorkerLost`); returns once they are gone."""
        with self._lock:
            self._closing = self._killing = True
            self._cancel_pending()
        self._wake()
        self._thread.join(timeout_s)

    def __del__(self):
        # the wake-up pipe lives as long as the pool: a descriptor closed earlier could be
        # reused by another file, which a late submit() would then write to
        for fd in (getattr(self, "_wake_r", None), getattr(self, "_wake_w", None)):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)

    def pids(self) -> list[int]:
        """The workers' process ids (for tests and diagnostics)."""
        with self._lock:
            return [w.process.pid for w in self._workers]

    # -- the pool's thread ----------------------------------------------------------------

    def _wake(self) -> None:
        with contextlib.suppress(BlockingIOError, OSError):  # a wake-up already waits
            os.write(self._wake_w, b"x")

    def _cancel_pending(self) -> None:
        while self._pending:
            self._pending.popleft()[0].cancel()

    def _manage(self) -> None:
        try:
            while True:
                with self._lock:
                    if self._killing:
                        return
                    self._dispatch()
                    if self._closing and not self._pending and not any(
                            w.task for w in self._workers):
                        return
                    waiting = [self._wake_r]
                    for w in self._workers:
                        waiting += [w.conn, w.process.sentinel]
                ready = set(wait_for(waiting))
                if self._wake_r in ready:
                    os.read(self._wake_r, 4096)
                with self._lock:
                    for w in list(self._workers):
                        if w.conn in ready or w.process.sentinel in ready:
                            self._collect(w)
        finally:
            with self._lock:
                self._closing = True
                self._cancel_pending()
            self._stop_workers()

    def _dispatch(self) -> None:
        """Hand the pending tasks to idle workers, starting workers up to the pool's size."""
        idle = [w for w in self._workers if w.task is None]
        while self._pending:
            if not idle:
                if len(self._workers) >= self._size:
                    return
                idle.append(self._start_worker())
            fut, fn, args = self._pending.popleft()
            if not fut.running() and not fut.set_running_or_notify_cancel():
                continue  # cancelled
            w = idle.pop()
            try:
                w.conn.send((fn, args))
            except OSError:  # the worker died idle: the task goes to another
                self._pending.appendleft((fut, fn, args))
                continue
            except Exception as e:  # the task does not pickle
                fut.set_exception(e)
                idle.append(w)
                continue
            w.task = fut

    def _start_worker(self) -> _Worker:
        ours, theirs = self._context.Pipe()
        process = self._context.Process(target=_worker_main, args=(theirs, os.getpid()),
                                        name="lvnav-campaign-worker", daemon=True)
        process.start()
        theirs.close()
        worker = _Worker(process, ours)
        self._workers.append(worker)
        return worker

    def _collect(self, w: _Worker) -> None:
        """A worker's answer, or its end: its task's future fails and it leaves the pool."""
        answer, ended = None, False
        try:
            if w.conn.poll():
                answer = w.conn.recv()
        except (EOFError, OSError):
            ended = True  # its sentinel follows at once
        except Exception as e:  # an answer that does not unpickle here
            answer = (False, e)
        if answer is not None and w.task is not None:
            ok, value = answer
            fut, w.task = w.task, None
            if ok:
                fut.set_result(value)
            else:
                fut.set_exception(value)
        w.process.join(1.0 if ended else 0.0)
        if w.process.exitcode is not None:
            self._workers.remove(w)
            w.conn.close()
            if w.task is not None:
                w.task.set_exception(WorkerLost(_death(w.process.exitcode)))

    def _stop_workers(self) -> None:
        """Ask idle workers to stop (kill them all when terminating) and reap them."""
        with self._lock:
            workers, self._workers = self._workers, []
            for w in workers:
                if self._killing or w.task is not None:
                    w.process.terminate()
                else:
                    with contextlib.suppress(OSError):
                        w.conn.send(None)
        deadline = time.monotonic() + 2.0
        for w in workers:
            w.process.join(max(0.0, deadline - time.monotonic()))
            if w.process.exitcode is None:
                w.process.kill()
                w.process.join()
            w.conn.close()
            if w.task is not None:
                w.task.set_exception(WorkerLost("worker stopped: the pool was terminated"))


def process_pool(workers: int) -> WorkerPool:
    """The default engine: a local :class:`WorkerPool` of ``workers`` processes."""
    return WorkerPool(workers)


def run_campaign(scenario: Scenario, seeds: Iterable[int], folder: str | Path,
                 workers: int | None = None, executor=None,
                 reducer: Reducer | str = default_reducer,
                 progress: Callable[[int, int], None] | None = None,
                 fields: dict[str, Field] | None = None,
                 retry_failed: bool = False) -> CampaignResult:
    """Run ``scenario`` once per seed, storing each reduced result as soon as it finishes.

    Args:
        seeds: distinct non-negative integers.
        folder: the campaign folder; a campaign already there is resumed (its finished and failed
            seeds are not run again) provided it is of the same scenario, apart from the seed.
        workers: size of the default local process pool (default: the CPUs available; 0 runs
            in this process). Ignored when ``executor`` is given.
        executor: anything with ``submit(fn, *args) -> future`` whose futures have ``result()``
            and ``add_done_callback``: a ``concurrent.futures`` executor or a
            ``dask.distributed.Client``. It is used as is and not shut down.
        reducer: ``reducer(RunResult) -> dict`` (JSON-able), a module-level function or its
            dotted name, so that it pickles to process and Dask workers.
        progress: ``progress(done, total)``, called once at the start (runs already on disk) and
            after every run that ends, done or failed.
        fields: ``{name: f(summary) -> float}`` aggregated into ``campaign.json``
            (default :data:`DEFAULT_FIELDS`).
        retry_failed: run again the seeds recorded as failed (a run is deterministic, so by
            default a failure stands).

    A run that raises is recorded in ``runs/seed_XXXXXX.failed.json`` and the campaign goes on.
    A run whose worker died (:class:`WorkerLost`: the default pool's) is run once more, and
    recorded as failed with the reason when it kills its worker again ("worker killed by signal
    9 twice"). A run whose future fails otherwise (an executor's lost worker, a cancelled task)
    is reported in :attr:`CampaignResult.missing` and is run again when the campaign is resumed.
    An exception that ends the campaign (KeyboardInterrupt, an OSError writing a record) kills
    the default pool's workers before it propagates: the runs they were doing are lost, every
    finished one is on disk, and the campaign resumes from them.
    """
    wall0 = time.perf_counter()
    folder = Path(folder)
    seeds = _check_seeds(seeds)
    reducer = resolve_reducer(reducer)
    name = reducer_name(reducer)
    if folder.exists() and not folder.is_dir():
        raise CampaignError(f"{folder}: the campaign folder must be a folder, and this is a file")

    text = to_yaml(scenario)
    scenario_file = folder / SCENARIO_FILE
    if scenario_file.is_file():
        _check_same_scenario(scenario_file, scenario)
    done, failed = _read_runs(folder)
    for record in [*done.values(), *failed.values()]:
        if record.get("reducer") != name:
            raise CampaignError(f"{folder}: its runs were reduced by {record.get('reducer')!r},"
                                f" not {name!r}; choose another folder")
    if not scenario_file.is_file():
        write_text(scenario_file, text)
    (folder / RUNS_FOLDER).mkdir(parents=True, exist_ok=True)
    _remove_temporaries(folder)

    importlib.import_module("scipy.stats")  # for the summary after the runs (see the imports)
    todo = [s for s in seeds if s not in done and (retry_failed or s not in failed)]
    finished = len(seeds) - len(todo)
    total = len(seeds)
    if progress is not None:
        progress(finished, total)

    own_pool = None
    if todo and executor is None:
        workers = default_workers() if workers is None else int(workers)
        if workers < 0:
            raise CampaignError(f"workers must be 0 or more, not {workers}")
        if workers == 0:
            executor = SerialExecutor()
        else:
            try:
                pickle.dumps(reducer)
            except (pickle.PicklingError, AttributeError, TypeError) as e:
                raise CampaignError(f"reducer {name!r} does not pickle to worker processes "
                                    f"({e}); make it a module-level function") from None
            executor = own_pool = process_pool(min(workers, len(todo)))

    ran: list[int] = []
    lost: dict[int, str] = {}
    deaths: dict[int, str] = {}  # seeds whose worker died once: run again
    ended: queue.Queue = queue.Queue()
    futures: list = []
    started: dict[int, float] = {}

    def submit(seed: int) -> None:
        started[seed] = time.perf_counter()
        fut = executor.submit(_task, scenario, seed, reducer)
        futures.append(fut)  # a Dask future must stay referenced until it ends
        fut.add_done_callback(lambda f, s=seed: ended.put((s, f)))

    try:
        for seed in todo:
            submit(seed)
        running = len(todo)
        while running:
            seed, fut = ended.get()
            running -= 1
            try:
                record = fut.result()
            except WorkerLost as e:  # its worker died: once more, then a failure
                if seed not in deaths:
                    deaths[seed] = e.reason
                    submit(seed)
                    running += 1
                    continue
                record = _killed_twice(seed, name, deaths[seed], e.reason,
                                       time.perf_counter() - started[seed])
            except Exception as e:  # the executor lost the run: not recorded, rerun on resume
                lost[seed] = f"{type(e).__name__}: {e}"
                continue
            if record.get("status") == "ok":
                write_json(run_path(folder, seed), record)
                failed.pop(seed, None)
                run_path(folder, seed, failed=True).unlink(missing_ok=True)
                done[seed] = record
            else:
                write_json(run_path(folder, seed, failed=True), record)
                failed[seed] = record
            ran.append(seed)
            finished += 1
            if progress is not None:
                progress(finished, total)
    except BaseException:  # Ctrl-C, SIGTERM, a full disk: the finished runs are on disk
        for fut in futures:
            fut.cancel()
        if own_pool is not None:
            own_pool.terminate()
            own_pool = None
        raise
    finally:
        if own_pool is not None:
            own_pool.shutdown(wait=True)

    result = _result(folder, seeds, done, failed, ran, time.perf_counter() - wall0)
    meta = campaign_summary(result, fields, scenario.name, name)
    meta["campaign_wall_time_s"] = result.wall_time_s
    meta["lost"] = {str(s): lost[s] for s in sorted(lost)}
    meta["worker_deaths"] = {str(s): deaths[s] for s in sorted(deaths)}
    write_json(folder / CAMPAIGN_FILE, meta)
    return result
