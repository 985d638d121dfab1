"""What importing lvnav costs: building and flying a diagram needs neither scipy nor
matplotlib at import time (each is imported by the function that uses it), nor does the
command line before it runs a command."""

import subprocess
import sys

import pytest
from conftest import REPO

HEAVY = ("scipy", "matplotlib")


@pytest.mark.parametrize("module", ["lvnav.diagram", "lvnav.simulation", "lvnav.cli",
                                    "lvnav.montecarlo", "lvnav.results"])
def test_importing_loads_no_scipy_or_matplotlib(module):
    code = (f"import sys, {module}; "
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r}))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=REPO, check=True, timeout=120)
    assert done.stdout.strip() == "[]", done.stdout
