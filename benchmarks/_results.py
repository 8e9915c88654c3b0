"""The JSON a speed benchmark writes with ``--out FILE``, shared by the scripts.

Each script gathers its medians, its peer's figures and ratios, its targets and
settings in a dict; :func:`write_results` adds what every such file carries (the
run's wall time, whether it was the quick mode, the versions of the packages timed)
and writes it. ``docs/results_tables.py record`` copies the file to
``docs/results/`` and the manual's speed tables are made from it.
"""

from __future__ import annotations

import json
import os
import platform
import time
from importlib import metadata
from pathlib import Path

IMPORTED = time.perf_counter()


def run_seconds() -> float:
    """Wall time since this process started (Linux); elsewhere since this module's import."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return time.perf_counter() - IMPORTED


def versions(*packages: str) -> dict[str, str]:
    """Python's version and that of each installed distribution in `packages`."""
    found = {"python": platform.python_version()}
    for package in ("parametric-hmm", "numpy", *packages):
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            pass
    return found


def write_results(path, results: dict, *, quick: bool, packages: tuple[str, ...] = ()) -> Path:
    """Write `results` with ``seconds``, ``quick`` and ``versions`` to `path` as JSON.

    Parameters
    ----------
    path : str or Path
        The file to write; its folder is made if needed.
    results : dict
        The benchmark's figures (JSON-serialisable).
    quick : bool
        Whether the run used the script's quick settings.
    packages : tuple of str
        Distributions timed besides parametric-hmm and numpy (the peers, numba).

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    document = {
        **results,
        "seconds": round(run_seconds(), 1),
        "quick": quick,
        "versions": versions(*packages),
    }
    path.write_text(json.dumps(document, indent=1) + "\n")
    return path
