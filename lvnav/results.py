"""Writing results: atomically, in self-describing formats (DESIGN section 8).

Every file is written to a temporary file in its destination folder and renamed into place, so an
interrupted run never leaves a half-written result that looks whole. Time series go to NetCDF
(classic format, which Python and MATLAB both read) with units and frame in each variable's
attributes; summaries to JSON; figures to PNG and SVG.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from lvnav import messages as msg


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; give it a normal file's mode
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path: str | Path, data) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")


def write_timeseries(path: str | Path, t_s: np.ndarray,
                     series: dict[str, tuple[msg.VectorLayout, np.ndarray]],
                     attributes: dict[str, str]) -> None:
    """Write logged vector signals to a NetCDF file, one variable per element.

    Args:
        series: ``{prefix: (layout, data)}`` with data of shape (n, layout.size); the variable
            of element ``f`` is ``<prefix>.<f>`` with its unit from the layout.
        attributes: global attributes (scenario name, seed, frames ...).
    """
    from scipy.io import netcdf_file  # deferred: building and flying a diagram needs no scipy

    with atomic_path(path) as tmp:
        f = netcdf_file(str(tmp), "w", version=2)
        try:
            for key, value in attributes.items():
                setattr(f, key, value)
            f.createDimension("time", len(t_s))
            v = f.createVariable("time", "d", ("time",))
            v[:] = t_s
            v.units = "s"
            v.long_name = "time from lift-off"
            for prefix, (layout, data) in series.items():
                for i, (name, unit) in enumerate(zip(layout.fields, layout.units, strict=True)):
                    var = f.createVariable(f"{prefix}.{name}", "d", ("time",))
                    var[:] = data[:, i]
                    var.units = unit
                    var.layout = layout.name
        finally:
            f.close()


def read_timeseries(path: str | Path) -> dict[str, np.ndarray]:
    """Read a file written by :func:`write_timeseries` back into arrays."""
    from scipy.io import netcdf_file

    with netcdf_file(str(path), "r", mmap=False) as f:
        return {name: np.array(var[:]) for name, var in f.variables.items()}
