"""One grasp benchmark run: load, fold, fit and predict every method, write the results.

:func:`run_grasp_benchmark` is what ``phmm benchmark grasp`` calls. It
writes ``results.json``, ``predictions.csv``, ``report.md`` and two figures
into ``out`` and returns the results.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from parametric_hmm._core.blas import serial_blas
from parametric_hmm.exceptions import ConvergenceWarning
from parametric_hmm.execution.local import Each, map_chunks

from .data import (
    FRACTIONS,
    cut,
    leave_one_participant_out,
    load_grasp_data,
    mixed_folds,
    participant_split,
)
from .methods import APERTURES, DTWNearest, GraspPHMM, MiniRocketSize, PerFractionTrees, SizeHMMs
from .report import summarize, write_outputs
from .synthesis import run_synthesis

__all__ = ["ADAPT_TRIALS", "METHODS", "RECOMMENDED", "run_grasp_benchmark"]

METHODS = {
    "phmm": lambda: GraspPHMM(),
    "phmm_no_ratios": lambda: GraspPHMM(ratios=()),
    "phmm_3_apertures": lambda: GraspPHMM(apertures=APERTURES, ratios=()),
    "phmm_no_wrist": lambda: GraspPHMM(wrist=False),
    "phmm_no_person": lambda: GraspPHMM(person=False),
    "size_hmms": lambda: SizeHMMs(),
    "extra_trees_per_fraction": lambda: PerFractionTrees(wrist=False),
    "extra_trees_wrist_per_fraction": lambda: PerFractionTrees(wrist=True),
    "minirocket": lambda: MiniRocketSize(),
    "dtw_1nn": lambda: DTWNearest(),
}
"""Method name -> factory, in the order of the report."""

RECOMMENDED = "phmm"
"""The method docs/grasping.md recommends."""

ADAPT_TRIALS = 10
"""Unlabelled trials of the ``adapted."10"`` level, drawn with seed 0 per person."""


def _predict_all(method, data, rows, adapt_level):
    """Rows of predictions of one (possibly adapted) method on trials ``rows``."""
    out, seconds = [], []
    for k in rows:
        X = data.movements.sequences[k]
        for fraction in FRACTIONS:
            frames = cut(X, fraction)
            start = time.perf_counter()
            args = (frames, fraction) if method.told_fraction else (frames,)
            edge = method.predict(*args)
            seconds.append(time.perf_counter() - start)
            out.append((int(k), fraction, adapt_level, float(edge)))
    return out, seconds


@serial_blas
def _run_fold(shared, item):
    """Every method on one fold: (fold name, method name, prediction rows, seconds, draws)."""
    data, adapt = shared
    fold, name = item
    with warnings.catch_warnings():
        # EM stops at n_iter=30 on some folds; the models are scored either way
        warnings.simplefilter("ignore", ConvergenceWarning)
        method = METHODS[name]().fit(data.movements[fold.train], data.sizes[fold.train])
    draws = {}
    if adapt or not method.adapts:
        rows, seconds = _predict_all(method, data, fold.test, "0")
    else:  # people mixed: each test person's states are those of their training trials
        rows, seconds = [], []
        for person in dict.fromkeys(data.participants[fold.test]):
            known = fold.train[data.participants[fold.train] == person]
            mine = fold.test[data.participants[fold.test] == person]
            seen = method.adapt([data.movements.sequences[k] for k in known])
            more, times = _predict_all(seen, data, mine, "0")
            rows, seconds = rows + more, seconds + times
    if adapt and method.adapts:
        for person in dict.fromkeys(data.participants[fold.test]):
            mine = fold.test[data.participants[fold.test] == person]
            everyone = method.adapt([data.movements.sequences[k] for k in mine])
            rows += _predict_all(everyone, data, mine, "all")[0]
            rng = np.random.default_rng(0)
            chosen = np.sort(rng.choice(mine, size=min(ADAPT_TRIALS, len(mine) - 1),
                                        replace=False))  # fmt: skip
            draws[person] = [data.files[k] for k in chosen]
            few = method.adapt([data.movements.sequences[k] for k in chosen])
            rows += _predict_all(few, data, np.setdiff1d(mine, chosen), "10")[0]
    return fold.name, name, rows, seconds, draws


def _processor() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux), or what ``platform`` says."""
    import platform

    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _run_facts(seconds: float, n_jobs) -> dict:
    """When, where and with what versions the run ran."""
    import datetime
    import os
    import platform
    import sys
    from importlib.metadata import PackageNotFoundError, version

    versions = {"python": platform.python_version()}
    for package in ("parametric-hmm", "numpy", "scipy", "numba", "scikit-learn", "aeon"):
        try:
            versions[package] = version(package)
        except PackageNotFoundError:
            versions[package] = None
    return {
        "command": " ".join(["phmm", *sys.argv[1:]]) if sys.argv[0].endswith("phmm") else None,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "hardware": f"{platform.machine()}, {os.cpu_count()} cores ({_processor()})",
        "n_jobs": n_jobs,
        "seconds": round(seconds, 1),
        "versions": versions,
    }


def run_grasp_benchmark(
    data_dir,
    *,
    protocol: str = "lopo",
    train=None,
    test=None,
    methods=None,
    out=None,
    quick: bool = False,
    n_jobs: int | None = None,
    participants=None,
    synthesis: bool = True,
) -> dict:
    """Run the grasp benchmark on the reach-to-grasp capture.

    Parameters
    ----------
    data_dir : str or path-like
        The folder holding ``dataset/`` (or ``dataset/`` itself).
    protocol : {"lopo", "mixed"}
        Leave-one-participant-out, or 5 folds stratified by size with people
        mixed (seed 0). ``train`` and ``test`` (participant ids) give one
        split instead. Across people, a method with per-person features is
        also scored adapted on the test person's unlabelled trials (all of
        them, and 10); with people mixed, a test trial's person states are
        fitted on that person's training trials.
    methods : sequence of str, optional
        Names in :data:`METHODS` (default all).
    out : str or path-like, optional
        Folder for the outputs (created).
    quick : bool
        A smoke run: the first two folds, the PHMM and Extra Trees only.
    n_jobs : int, optional
        Worker processes over (fold, method) tasks (``-1``: every core).
    participants : iterable, optional
        Participants to load (default every folder found).
    synthesis : bool
        Also synthesize M from S and L (:func:`.synthesis.run_synthesis`;
        not with ``protocol="mixed"``).

    Returns
    -------
    dict
        The content of ``results.json``.
    """
    started = time.time()
    if protocol not in ("lopo", "mixed"):
        raise ValueError(f'protocol must be "lopo" or "mixed" (got {protocol!r})')
    names = list(methods or (["phmm", "extra_trees_per_fraction"] if quick else METHODS))
    unknown = [name for name in names if name not in METHODS]
    if unknown:
        raise ValueError(f"unknown methods {unknown}; known: {', '.join(METHODS)}")
    data = load_grasp_data(data_dir, participants)
    if (train is None) != (test is None):
        raise ValueError("give both train and test participants, or neither")
    if train is not None:
        folds, protocol = participant_split(data, train, test), "split"
    elif protocol == "lopo":
        folds = leave_one_participant_out(data)
    else:
        folds = mixed_folds(data)
    if quick:
        folds = folds[:2]
    adapt = protocol != "mixed"
    tasks = [(fold, name) for fold in folds for name in names]
    done = map_chunks(Each(_run_fold), tasks, shared=(data, adapt), n_jobs=n_jobs,
                      prefer="processes", chunk_size=1)  # fmt: skip
    results = summarize(data, folds, names, done, protocol=protocol, quick=quick)
    results["recommended"] = RECOMMENDED if RECOMMENDED in names else None
    if synthesis and protocol != "mixed":
        results["synthesis"] = run_synthesis(data, folds)
    results["run"] = _run_facts(time.time() - started, n_jobs)
    if out is not None:
        write_outputs(Path(out), results, data, done)
    return results
