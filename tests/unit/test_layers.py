"""The layers the code obeys: the import-linter contracts of pyproject.toml (DESIGN section 3).

Validated: every contract is kept by the tree; and each contract can fail: on a copy of the
package in a temporary folder, one deliberately forbidden import that breaks that contract (and
no other) is reported as breaking it. The linter runs in a fresh interpreter whose path starts
at the package it checks, so that it reads the copy and not the installed tree.
"""

import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = ROOT / "pyproject.toml"

_LINT_IMPORTS = "import sys; from importlinter.cli import lint_imports_command; " \
    "sys.exit(lint_imports_command())"


def _lint(package_parent: Path, contracts: list[str]) -> tuple[bool, str]:
    """(kept, report) of ``lint-imports`` on the given contracts of pyproject.toml, checking the
    lvnav package under ``package_parent``."""
    env = dict(os.environ, PYTHONPATH=str(package_parent))
    command = [sys.executable, "-c", _LINT_IMPORTS, "--no-cache", "--no-logo", str(PYPROJECT)]
    for contract in contracts:
        command += ["--contract", contract]
    done = subprocess.run(command, cwd=package_parent, env=env, capture_output=True, text=True,
                          timeout=300)
    report = done.stdout + done.stderr
    assert done.returncode in (0, 1), report
    kept = done.returncode == 0
    assert kept or "BROKEN" in report, report  # a failure to run is not a broken contract
    return kept, report


def _contract_ids() -> list[str]:
    config = tomllib.loads(PYPROJECT.read_text())["tool"]["importlinter"]
    return [contract["id"] for contract in config["contracts"]]


BREAKS = {
    # the receiver's PVT filter reaching for the truth's receiver model
    "onboard-imports-no-truth": ("navigation/gps_pvt.py", "lvnav.sensors.gps.receiver_model"),
    # the truth's IMU reading the onboard model of the Earth
    "truth-imports-nothing-onboard": ("sensors/strapdown_imu.py",
                                      "lvnav.navigation.onboard_model"),
    # an analysis tool reading the scenario (which composes the elements' configs)
    "physics-knows-no-assembly": ("analysis/allan.py", "lvnav.scenario"),
    # a shared model reaching up to the results files
    "models-below-elements": ("models/grades.py", "lvnav.results"),
    # a shared model importing Drake
    "models-without-drake": ("models/processes.py", "pydrake.systems.framework"),
    # the cycle the visibility rules and the receiver model once made
    "no-cycles": ("sensors/gps/visibility.py", "lvnav.sensors.gps.receiver_model"),
}
"""For each contract: the module (under lvnav/) that gets the import, and what it imports."""


def test_every_contract_has_a_breaking_case():
    """Reference: the contracts of pyproject.toml; each has its case below."""
    assert sorted(_contract_ids()) == sorted(BREAKS)


def test_the_tree_keeps_every_contract():
    """Reference: pyproject.toml's contracts on this tree: all kept."""
    kept, report = _lint(ROOT, [])
    assert kept, report
    assert f"Contracts: {len(BREAKS)} kept, 0 broken." in report


ALSO_BROKEN = {
    # the assembly imports every physics package, so an import from the physics up into the
    # scenario also closes a cycle between the two sibling packages
    "physics-knows-no-assembly": ("no-cycles",),
}
"""Contracts that a deliberate break of another necessarily breaks as well."""


@pytest.mark.parametrize("contract", sorted(BREAKS))
def test_each_contract_can_fail(contract, tmp_path):
    """Reference: one forbidden import added to a copy of the package: the linter reports the
    contract it breaks as broken and keeps the others."""
    shutil.copytree(ROOT / "lvnav", tmp_path / "lvnav",
                    ignore=shutil.ignore_patterns("__pycache__"))
    module, imported = BREAKS[contract]
    path = tmp_path / "lvnav" / module
    path.write_text(path.read_text() + f"\nimport {imported}  # deliberately forbidden\n")
    kept, report = _lint(tmp_path, [contract])
    assert not kept, report
    others = [other for other in BREAKS
              if other != contract and other not in ALSO_BROKEN.get(contract, ())]
    kept, report = _lint(tmp_path, others)
    assert kept, report
