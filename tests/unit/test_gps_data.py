"""Where the GNSS reference data of the GPS tests come from, and that the project's copy is true.

The reference files are real IGS / broadcast products described in ``tests/data/gnss/README.md``
(origin, date and the agreement an independent IS-GPS-200 implementation reaches on them).
The tests read them from the shared reference folder ``../shared/refdata/gnss`` next to the
repository when it exists, and otherwise from the copy the project keeps in
``tests/data/gnss/``, so that CI and a fresh clone run the same tests (``conftest.gnss_path``).
"""

import hashlib

import pytest
from conftest import GNSS_COPY, GNSS_SHARED

COPY_DIRECTORY = GNSS_COPY
SHARED_DIRECTORY = GNSS_SHARED

USED_FILES = (
    "README.md",
    "brdc1820.10n",
    "brdc1830.10n",
    "igs15904.sp3",
    "igs15904.clk",
    "brdc1180.21n",
    "COD0MGXFIN_20211180000_01D_05M_ORB.SP3",
    "COD0MGXFIN_20211180000_01D_30S_CLK.CLK",
    "BRDM00DLR_S_20230730000_01D_MN.rnx",
    "COD0OPSRAP_20230730000_01D_05M_ORB.SP3",
    "yuma377.txt",
    "sem387.txt",
)
"""Files the GPS tests read; each is in the copy."""


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("name", USED_FILES)
def test_copy_holds_every_file_the_tests_use(name):
    """The project's copy alone is enough to run the tests (a fresh clone without ../shared)."""
    assert (COPY_DIRECTORY / name).is_file()


@pytest.mark.skipif(not SHARED_DIRECTORY.is_dir(), reason="no shared reference folder")
@pytest.mark.parametrize("name", USED_FILES)
def test_copy_is_byte_for_byte_the_shared_file(name):
    """Each copied file is unmodified: its SHA-256 equals that of the shared reference file."""
    assert _digest(COPY_DIRECTORY / name) == _digest(SHARED_DIRECTORY / name)
