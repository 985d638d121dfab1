"""Shared fixtures: the reference scenario and paths to the repository's files.

The tests are in three tiers (DESIGN section 3): ``unit/`` (plain model functions, no
simulation), ``component/`` (one element or a few in a small diagram) and ``flight/`` (the
reference diagrams flown). Every test that flies more than a few seconds of a diagram is marked
``slow``: ``pytest -m "not slow"`` is the inner loop, CI runs everything.
"""

from pathlib import Path

import pytest

from lvnav.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
"""The repository root (this file is ``<repo>/tests/conftest.py``)."""
SCENARIOS = REPO / "scenarios"
REFERENCE = SCENARIOS / "vv01_lares.yaml"

GNSS_COPY = REPO / "tests" / "data" / "gnss"
"""The project's copy of the GNSS reference files the tests use (tests/data/gnss/README.md)."""
GNSS_SHARED = REPO.parent / "shared" / "refdata" / "gnss"
"""The shared reference folder beside the repository, preferred when it exists."""


def gnss_data_directory() -> Path:
    """The folder the tests read: the shared reference folder if present, else the copy."""
    return GNSS_SHARED if GNSS_SHARED.is_dir() else GNSS_COPY


def gnss_path(name) -> Path:
    """Path of the GNSS reference file ``name`` (see ``gnss_data_directory``)."""
    return gnss_data_directory() / name


@pytest.fixture(scope="session")
def vv01():
    """The VV01 reference scenario as loaded from its file (do not mutate: copy first)."""
    return load_scenario(REFERENCE)
