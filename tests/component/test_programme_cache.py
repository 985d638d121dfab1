"""The disk cache of the guidance programmes (lvnav.programmes): what is read back is what was
computed, bit for bit; a second build flies nothing; the key follows the nominal scenario, the
ephemeris file and the code; a bad file or folder costs a recomputation, never an error.

Every test points ``LVNAV_CACHE_DIR`` at its own temporary folder and empties the in-process
cache, so that each build below either flies the nominal run or reads the disk.
"""

import copy
import os
import sys
import threading
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from conftest import gnss_path

from lvnav import messages as msg
from lvnav import programmes
from lvnav.control.guidance import Programme


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache folder of the test's own, and an empty in-process cache."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(programmes.CACHE_ENV, str(folder))
    monkeypatch.setattr(programmes, "_CACHE", {})
    return folder


class Flights:
    """Stands in for the nominal runs (``programmes._truth_log``) and counts them: times every
    0.5 s over 400 s and a truth state of seeded random numbers (the quaternion normalised by
    the programme code itself)."""

    def __init__(self):
        self.count = 0

    def __call__(self, scenario, programme):
        self.count += 1
        rng = np.random.default_rng(self.count)
        t_s = np.arange(0.0, 400.0, 0.5)
        return t_s, rng.standard_normal((t_s.size, msg.TRUTH_STATE.size))


@pytest.fixture
def flights(monkeypatch):
    counter = Flights()
    monkeypatch.setattr(programmes, "_truth_log", counter)
    return counter


def forget():
    """A new process: the in-process cache emptied, the disk cache kept."""
    programmes._CACHE.clear()


def assert_bitwise_equal(a: Programme, b: Programme):
    for f in fields(Programme):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x is None:
            assert y is None, f.name
            continue
        assert x.dtype == y.dtype and x.shape == y.shape, f.name
        assert x.tobytes() == y.tobytes(), f.name


def cache_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_the_stage1_programme_read_back_is_the_flown_one_bit_for_bit(vv01, cache, monkeypatch):
    """The real nominal kinematic run, flown once into an empty cache; the second build (a new
    process's: the in-process cache emptied) reads it back without flying."""
    flown = []
    fly = programmes._truth_log

    def counting(scenario, programme):
        flown.append(scenario.simulation.plant_mode)
        return fly(scenario, programme)

    monkeypatch.setattr(programmes, "_truth_log", counting)
    computed = programmes.stage1_programme(vv01)
    assert flown == ["kinematic"]
    (name,) = cache_files(cache)
    assert name.startswith("stage1-") and name.endswith(".npz")
    forget()
    read = programmes.stage1_programme(vv01)
    assert flown == ["kinematic"]  # no second flight
    assert read is not computed
    assert_bitwise_equal(read, computed)
    assert read.traj_t_s is None


def test_the_trajectory_programme_and_its_stage1_base_are_cached(vv01, cache, flights):
    """The traditional algorithm's programme holds six arrays: all six read back exactly; it
    and the stage-1 programme it starts from are two files, and a second build flies neither."""
    computed = programmes.trajectory_programme(vv01)
    assert flights.count == 2  # the kinematic run, then the closed-loop one
    assert [n.split("-")[0] for n in cache_files(cache)] == ["stage1", "trajectory"]
    forget()
    read = programmes.trajectory_programme(vv01)
    assert flights.count == 2
    assert_bitwise_equal(read, computed)
    assert all(getattr(read, f.name) is not None for f in fields(Programme))
    assert_bitwise_equal(programmes.stage1_programme(vv01),
                         Programme(computed.t_s, computed.q_LB))
    assert flights.count == 2


def test_the_key_follows_the_nominal_scenario_not_the_seed(vv01, cache, flights):
    programmes.stage1_programme(vv01)
    other_seed = copy.deepcopy(vv01)
    other_seed.seed = vv01.seed + 11
    other_seed.simulation.end_time_s = 42.0  # the length of the run is not the programme's
    forget()
    programmes.stage1_programme(other_seed)
    assert flights.count == 1 and len(cache_files(cache)) == 1
    heavier = copy.deepcopy(vv01)
    heavier.vehicle.stages[0].dry_mass_kg += 100.0
    forget()
    programmes.stage1_programme(heavier)
    assert flights.count == 2 and len(cache_files(cache)) == 2


def test_a_change_of_the_code_or_the_versions_makes_a_new_key(vv01, cache, flights,
                                                                monkeypatch):
    programmes.stage1_programme(vv01)
    version = programmes.code_version()
    assert "lvnav-sha256 " in version and f"numpy-{np.__version__}" in version
    assert "drake-" in version and "scipy-" in version
    monkeypatch.setattr(programmes, "code_version", lambda: version + " edited")
    forget()
    programmes.stage1_programme(vv01)
    assert flights.count == 2 and len(cache_files(cache)) == 2


def test_the_code_version_hashes_the_package_files(tmp_path, monkeypatch):
    """On a copy of two files standing for the package: editing one byte changes the hash."""
    package = tmp_path / "lvnav"
    package.mkdir()
    (package / "a.py").write_text("x = 1\n")
    (package / "b.py").write_text("y = 2\n")
    monkeypatch.setattr(programmes, "__file__", str(package / "programmes.py"))
    programmes.code_version.cache_clear()
    try:
        before = programmes.code_version()
        (package / "b.py").write_text("y = 3\n")
        programmes.code_version.cache_clear()
        after = programmes.code_version()
    finally:
        programmes.code_version.cache_clear()
    assert before != after
    assert before.splitlines()[1:] == after.splitlines()[1:]  # the same versions


def test_the_key_follows_the_ephemeris_file(vv01, cache, flights, tmp_path):
    almanac = tmp_path / "almanac.txt"
    almanac.write_bytes(gnss_path("yuma377.txt").read_bytes())
    s = copy.deepcopy(vv01)
    s.gps.ephemeris_file = str(almanac)
    programmes.stage1_programme(s)
    forget()
    programmes.stage1_programme(s)
    assert flights.count == 1
    almanac.write_bytes(almanac.read_bytes() + b"\n")
    forget()
    programmes.stage1_programme(s)
    assert flights.count == 2 and len(cache_files(cache)) == 2


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "other key"])
def test_a_damaged_file_is_recomputed_and_rewritten(vv01, cache, flights, damage):
    computed = programmes.stage1_programme(vv01)
    (path,) = cache.iterdir()
    good = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not a cache file\n" * 10)
    elif damage == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    else:  # a whole file, stored under another key (a hash collision, or a copied file)
        np.savez(path, key=np.array("another key"), t_s=computed.t_s, q_LB=computed.q_LB + 1.0)
    forget()
    again = programmes.stage1_programme(vv01)
    assert flights.count == 2  # recomputed, no error
    assert path.read_bytes() != b"" and cache_files(cache) == [path.name]
    forget()
    read = programmes.stage1_programme(vv01)
    assert flights.count == 2  # the rewritten file serves the next build
    assert_bitwise_equal(read, again)


def test_a_folder_that_cannot_be_written_falls_back_to_computing(vv01, tmp_path, monkeypatch,
                                                                 flights):
    """The cache folder's parent is a file: creating the folder fails (even for root)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("in the way\n")
    monkeypatch.setenv(programmes.CACHE_ENV, str(blocker / "cache"))
    monkeypatch.setattr(programmes, "_CACHE", {})
    first = programmes.stage1_programme(vv01)
    forget()
    second = programmes.stage1_programme(vv01)
    assert flights.count == 2  # each build computed it, without an error
    assert first.q_LB.shape == second.q_LB.shape == (800, 4)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_off_turns_the_disk_cache_off(vv01, tmp_path, monkeypatch, flights):
    monkeypatch.setenv(programmes.CACHE_ENV, "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.setattr(programmes, "_CACHE", {})
    assert programmes.cache_folder() is None
    programmes.stage1_programme(vv01)
    forget()
    programmes.stage1_programme(vv01)
    assert flights.count == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(sys.platform in ("win32", "darwin"), reason="the Linux (XDG) folder")
def test_the_default_folder_is_the_user_cache(tmp_path, monkeypatch):
    monkeypatch.delenv(programmes.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert programmes.cache_folder() == tmp_path / "xdg" / "lvnav"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert programmes.cache_folder() == tmp_path / "home" / ".cache" / "lvnav"


def test_writers_of_the_same_key_at_once_leave_one_whole_file(vv01, cache, flights):
    """Eight writers at once (as campaign workers that all missed the cache): one whole file,
    no temporary file left, and it reads back exactly."""
    prog = programmes.stage1_programme(vv01)
    key = programmes._key(vv01, "stage1")
    where = programmes._cache_file(key, vv01)
    start = threading.Barrier(8)

    def write():
        start.wait()
        for _ in range(5):
            programmes._write(where, prog)

    writers = [threading.Thread(target=write) for _ in range(8)]
    for w in writers:
        w.start()
    for w in writers:
        w.join()
    assert cache_files(cache) == [where[0].name]
    assert_bitwise_equal(programmes._read(where), prog)


def test_the_tests_never_use_the_user_s_cache():
    """The session's conftest points the cache at a temporary folder of its own."""
    folder = programmes.cache_folder()
    assert folder is not None
    assert Path(os.environ[programmes.CACHE_ENV]) == folder
    assert folder.resolve() != (Path.home() / ".cache" / "lvnav").resolve()
    assert "lvnav-test-cache-" in folder.name
