"""One pointing benchmark run: load, fold, fit and predict every method, synthesize, write.

:func:`run_pointing_benchmark` is what ``phmm benchmark pointing`` calls. It
writes ``results.json``, ``predictions.csv``, ``report.md`` and three
figures into ``out`` and returns the results.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from parametric_hmm._core.blas import serial_blas
from parametric_hmm.execution.local import Each, map_chunks

from .clock import MOVEMENT_FRACTIONS
from .figures import plot_early, plot_error_per_target, plot_synthesis_example
from .protocols import (
    ADAPTATION_LEVELS,
    Fold,
    PointingData,
    leave_one_participant_out,
    participant_split,
    run_fold,
    thesis_folds,
)
from .registry import MethodSpec, default_specs
from .report import (
    THESIS,
    adaptation_trials,
    markdown_report,
    method_summary,
    write_predictions,
    write_results,
)
from .synthesis import SynthesisFold, run_synthesis_fold

__all__ = [
    "PROTOCOLS",
    "QUICK_PHMM",
    "RECOMMENDED",
    "SYNTHESIS_FOLDS",
    "run_pointing_benchmark",
    "summarize_synthesis",
]

PROTOCOLS = {
    "lopo": "leave-one-participant-out (across people)",
    "thesis": "5 folds stratified by target, people mixed (like the thesis)",
    "split": "one split by participant",
}
"""Protocol name -> what it means."""

QUICK_PHMM = {"n_states": 8, "min_duration": 2, "max_duration": 6, "n_samples": 40, "n_iter": 10}
"""PHMM options of a ``quick`` run (a smoke test, not a measurement)."""

SYNTHESIS_FOLDS = 4
"""Folds the synthesis experiment runs on by default (evenly spread)."""

RECOMMENDED = {"method": "pointing", "adapt": "10"}
"""What the documentation recommends (docs/pointing.md): the ``pointing`` method
(:class:`~.recommended.PointingPredictor`), adapted on 10 unlabelled trials of the person."""


def run_pointing_benchmark(
    data_dir,
    *,
    protocol: str = "lopo",
    train: Iterable | None = None,
    test: Iterable | None = None,
    out=None,
    quick: bool = False,
    specs: Sequence[MethodSpec] | None = None,
    synthesis: bool = True,
    synthesis_folds: int | None = SYNTHESIS_FOLDS,
    progress: bool = True,
    n_jobs: int | None = None,
    client=None,
) -> dict:
    """Run the pointing benchmark on a capture in the ``modelling-human-pointing`` layout.

    Parameters
    ----------
    data_dir : str or path-like
        The folder holding ``raw_data/`` (or ``raw_data/`` itself).
    protocol : {"lopo", "thesis"}
        Leave-one-participant-out over the participants found, or 5
        stratified folds over all trials. Giving ``train`` and ``test``
        makes it one split by participant (``"split"``).
    train, test : iterable of participant ids, optional
        One split: train on these participants, test on those.
    out : path-like, optional
        Folder for the files (created); ``None`` writes nothing.
    quick : bool
        A smoke run: at most 2 folds, small PHMMs (:data:`QUICK_PHMM`).
    specs : sequence of MethodSpec, optional
        Methods to run. Default: every registered method.
    synthesis : bool
        Also run the synthesis experiment (participant protocols only).
    synthesis_folds : int or None
        Run it on at most this many of the folds, evenly spread (by default
        4: of 8 participants, folds 1, 3, 6 and 8; a synthesis fold costs
        two PHMM fits and a reference per person and target); ``None``: all.
    progress : bool
        Show a progress bar.
    n_jobs : int, optional
        Worker processes on this machine for the folds (``-1``: every core).
    client : dask.distributed.Client, optional
        Run the folds as tasks on this Dask cluster instead (the data travel
        to each worker once). The results are the same however they run.

    Returns
    -------
    dict
        What ``results.json`` holds: ``methods.<name>`` scores (see
        :func:`~parametric_hmm.experiments.pointing.report.method_summary`),
        ``recommended`` (the method the documentation recommends, if run)
        and ``recommended_adapt`` (its adaptation level), ``adaptation_trials``
        (level -> person -> trial ids adapted on), ``synthesis.<model>``,
        ``trials`` (counts used and dropped), ``reference.thesis``,
        ``folds``, ``protocol``, ``seconds``.
    """
    started = time.perf_counter()
    if (train is None) != (test is None):
        raise ValueError("give both --train and --test (participant ids), or neither")
    if train is not None:
        protocol = "split"
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {', '.join(PROTOCOLS)} (got {protocol!r})")
    data = PointingData.load(data_dir)
    folds = _folds(data, protocol, train, test)
    if quick:
        folds = folds[:2]
    specs = list(default_specs() if specs is None else specs)
    if quick:
        specs = [_quick(spec) for spec in specs]
    people_mixed = protocol == "thesis"  # no new person: nothing to adapt to, no early scores
    fractions = () if people_mixed else MOVEMENT_FRACTIONS
    levels = () if people_mixed else ADAPTATION_LEVELS
    synthesize = synthesis and protocol != "thesis"
    synthesis_on = _spread(folds, synthesis_folds) if synthesize else []
    where = {"n_jobs": n_jobs, "client": client, "prefer": "processes", "chunk_size": 1}
    jobs = [(spec, fold, fractions, levels) for spec in specs for fold in folds]
    outcomes = map_chunks(
        Each(_method_fold), jobs, shared=data, progress=progress, description="pointing folds",
        **where,
    )  # fmt: skip
    fold_results: dict[str, list] = {spec.name: [] for spec in specs}
    for (spec, *_), outcome in zip(jobs, outcomes, strict=True):
        fold_results[spec.name].append(outcome)
    quick_options = {"phmm_options": QUICK_PHMM, "n_states_reference": 10} if quick else {}
    synthesis_results: list[SynthesisFold] = map_chunks(
        Each(_synthesis_fold), [(fold, quick_options) for fold in synthesis_on], shared=data,
        progress=progress, description="pointing synthesis", **where,
    )  # fmt: skip
    methods = {name: method_summary(results, data) for name, results in fold_results.items()}
    results = {
        "protocol": protocol,
        "protocol_title": PROTOCOLS[protocol],
        "data": str(Path(data_dir)),
        "quick": quick,
        "folds": [fold.name for fold in folds],
        "trials": _counts(data, folds),
        "recommended": RECOMMENDED["method"] if RECOMMENDED["method"] in methods else None,
        "recommended_adapt": RECOMMENDED["adapt"] if levels else None,
        "methods": methods,
        "adaptation_trials": adaptation_trials(fold_results),
        "synthesis": summarize_synthesis(synthesis_results) if synthesis_results else {},
        "synthesis_folds": [fold.name for fold in synthesis_on],
        "reference": {"thesis": THESIS},
        "options": {spec.name: {"kind": spec.kind, **dict(spec.options or {})} for spec in specs},
    }
    results["seconds"] = time.perf_counter() - started
    if out is not None:
        _write(results, fold_results, synthesis_results, data, Path(out))
    return results


def _folds(data: PointingData, protocol: str, train, test) -> list[Fold]:
    if protocol == "split":
        return participant_split(data, train, test)
    if protocol == "thesis":
        return thesis_folds(data)
    return leave_one_participant_out(data)


def _spread(folds: list[Fold], count: int | None) -> list[Fold]:
    if count is None or count >= len(folds):
        return list(folds)
    if count < 1:
        raise ValueError(f"synthesis_folds must be at least 1 or None (got {count!r})")
    return [folds[int(k)] for k in np.unique(np.linspace(0, len(folds) - 1, count).round())]


def _quick(spec: MethodSpec) -> MethodSpec:
    if spec.kind in ("phmm_defaults",):
        return MethodSpec(spec.name, spec.kind, {**QUICK_PHMM, **dict(spec.options or {})})
    return spec


@serial_blas
def _method_fold(data: PointingData, job) -> object:
    """One method on one fold (a task), on one BLAS thread: its small solves lose to threading."""
    spec, fold, fractions, levels = job
    return run_fold(
        spec, fold.train, fold.test, data, fold=fold.name, fractions=fractions, levels=levels
    )


@serial_blas
def _synthesis_fold(data: PointingData, job) -> SynthesisFold:
    """The synthesis experiment on one fold (a task), on one BLAS thread."""
    fold, options = job
    return run_synthesis_fold(fold.train, fold.test, data, **options)


def _counts(data: PointingData, folds: list[Fold]) -> dict:
    used = np.unique(np.concatenate([np.concatenate([f.train, f.test]) for f in folds]))
    reasons: dict[str, int] = {}
    for item in data.dropped:
        reasons[item["reason"]] = reasons.get(item["reason"], 0) + 1
    return {
        "used": len(used),
        "loaded": len(data.movements),
        "dropped": len(data.dropped),
        "dropped_reasons": reasons,
        "dropped_trials": data.dropped,
        "participants": data.participants,
        "tested": int(sum(len(f.test) for f in folds)),
    }


def summarize_synthesis(folds: Sequence[SynthesisFold]) -> dict:
    """Mean eq. 3 errors (cm) per model and method over test people and targets."""
    summary = {}
    for model in folds[0].errors:
        tables = {
            key: np.concatenate([f.errors[model][key] for f in folds])
            for key in folds[0].errors[model]
        }
        targets = folds[0].targets[model]
        summary[model] = {
            "n_targets": len(targets),
            "n_references": int(np.sum(np.isfinite(tables["phmm"]))),
            **{f"{key}_cm": float(100 * np.nanmean(table)) for key, table in tables.items()},
            "per_target_phmm_cm": [
                {"target": [float(v) for v in t], "error_cm": float(100 * np.nanmean(column))}
                for t, column in zip(targets, tables["phmm"].T, strict=True)
            ],
        }
    return summary


def _write(results, fold_results, synthesis_folds, data, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_results(results, out / "results.json")
    write_predictions(fold_results, data, out / "predictions.csv")
    methods = results["methods"]
    shown = next((name for name in ("pointing", "phmm_pipeline") if name in methods), None)
    shown = shown or max(methods, key=lambda name: methods[name]["accuracy"])
    plot_error_per_target(
        methods[shown]["per_target"],
        out / "error_per_target.png",
        f"{shown}: mean error and accuracy per target ({results['protocol']})",
    )
    early = {name: s["early_movement"] for name, s in methods.items() if "early_movement" in s}
    if early:
        plot_early(early, out / "early.png")
    if synthesis_folds:
        plot_synthesis_example(
            synthesis_folds[0].examples["2x2x2"],
            out / "synthesis_example.png",
            "2x2x2 model (corners only)",
        )
    (out / "report.md").write_text(markdown_report(results))
