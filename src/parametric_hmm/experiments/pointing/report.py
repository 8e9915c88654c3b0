"""Scores, files and figures of a pointing benchmark run.

Every method's predictions (one 3-D position per test trial) are scored by
27-target accuracy (the nearest target to the prediction against the true
one) and by the distance of the prediction from the true target, in cm. The
run is written as ``results.json``, ``predictions.csv``, figures and
``report.md``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .methods import nearest_target
from .protocols import FoldResult, PointingData

__all__ = [
    "THESIS",
    "markdown_report",
    "method_summary",
    "score_predictions",
    "write_predictions",
    "write_results",
]

THESIS = {
    "accuracy": 0.8746,
    "error_mean_cm": 24.42,
    "note": "thesis (2020): SVMs on final-frame features, cross-validation folds whose split "
    "between people is not stated; quoted, not rerun",
}
"""The reference figures of the thesis that published the capture."""


def score_predictions(predictions, truth, targets) -> dict:
    """Accuracy and distance errors of predicted positions, overall and per target.

    Parameters
    ----------
    predictions, truth : array of shape (n, 3)
        Predicted and true target positions, metres.
    targets : array of shape (m, 3)
        The candidate targets; a prediction names its nearest one.

    Returns
    -------
    dict
        ``n_trials``, ``accuracy`` (fraction), ``error_mean_cm``,
        ``error_median_cm`` and ``per_target``: one ``{target, n_trials,
        accuracy, error_mean_cm}`` per target with test trials, ``target``
        in metres.
    """
    predictions = np.asarray(predictions, dtype=float).reshape(-1, 3)
    truth = np.asarray(truth, dtype=float).reshape(-1, 3)
    if predictions.shape != truth.shape or len(truth) == 0:
        raise ValueError(
            f"predictions and truth must be (n, 3) alike, n >= 1 (got {predictions.shape} "
            f"and {truth.shape})"
        )
    correct = nearest_target(predictions, targets) == nearest_target(truth, targets)
    errors = 100.0 * np.linalg.norm(predictions - truth, axis=1)
    true_class = nearest_target(truth, targets)
    per_target = []
    for k, target in enumerate(targets):
        rows = true_class == k
        if rows.any():
            per_target.append(
                {
                    "target": [float(v) for v in target],
                    "n_trials": int(rows.sum()),
                    "accuracy": float(correct[rows].mean()),
                    "error_mean_cm": float(errors[rows].mean()),
                }
            )
    return {
        "n_trials": len(truth),
        "accuracy": float(correct.mean()),
        "error_mean_cm": float(errors.mean()),
        "error_median_cm": float(np.median(errors)),
        "per_target": per_target,
    }


def method_summary(results: Sequence[FoldResult], data: PointingData) -> dict:
    """Scores of one method over all its folds (every test trial once per fold).

    Returns
    -------
    dict
        :func:`score_predictions` of all folds pooled, plus
        ``per_participant`` (accuracy and mean error per test participant),
        ``early`` (fraction -> scores, if the method predicts early),
        ``predict_ms`` (median over folds of the per-fold median time of one
        prediction), ``fit_seconds`` (mean per fold) and ``not_converged``
        (ConvergenceWarnings while fitting, all folds).
    """
    test = np.concatenate([r.test for r in results])
    predictions = np.concatenate([r.predictions for r in results])
    truth = data.movements.settings[test]
    targets = data.targets
    summary = score_predictions(predictions, truth, targets)
    subjects = data.subjects[test]
    summary["per_participant"] = {
        pid: _short(
            score_predictions(predictions[subjects == pid], truth[subjects == pid], targets)
        )
        for pid in data.participants
        if np.any(subjects == pid)
    }
    if all(r.early for r in results):
        summary["early"] = {
            f"{fraction:g}": _short(
                score_predictions(
                    np.concatenate([r.early[fraction] for r in results]), truth, targets
                )
            )
            for fraction in results[0].early
        }
    summary["predict_ms"] = float(np.median([r.predict_ms for r in results]))
    summary["fit_seconds"] = float(np.mean([r.fit_seconds for r in results]))
    summary["not_converged"] = int(sum(r.not_converged for r in results))
    return summary


def _short(scores: Mapping) -> dict:
    return {
        key: scores[key] for key in ("n_trials", "accuracy", "error_mean_cm", "error_median_cm")
    }


# ---------------------------------------------------------------------- files


def write_results(results: Mapping, path) -> Path:
    """Write the run's results as indented JSON."""
    path = Path(path)
    path.write_text(json.dumps(results, indent=2) + "\n")
    return path


def write_predictions(
    fold_results: Mapping[str, Sequence[FoldResult]], data: PointingData, path
) -> Path:
    """``predictions.csv``: ``method, participant, trial, x, y, z`` per method and test trial.

    ``trial`` is the dataset's trial id; x, y, z the predicted position in
    the capture's frame, metres.
    """
    path = Path(path)
    subjects = data.subjects
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["method", "participant", "trial", "x", "y", "z"])
        for name, results in fold_results.items():
            for result in results:
                for k, position in zip(result.test, result.predictions, strict=True):
                    writer.writerow(
                        [name, subjects[k], int(data.trials[k]), *(f"{v:.4f}" for v in position)]
                    )
    return path


# --------------------------------------------------------------------- report


def markdown_report(results: Mapping) -> str:
    """The run as Markdown tables: recognition, early prediction, synthesis, data."""
    lines = [f"# Pointing benchmark: {results['protocol_title']}", ""]
    counts = results["trials"]
    lines += [
        f"Data: {counts['used']} trials of participants {', '.join(counts['participants'])} "
        f"({counts['dropped']} broken trials dropped: "
        f"{', '.join(f'{n} {k}' for k, n in counts['dropped_reasons'].items()) or 'none'}). "
        f"Folds: {len(results['folds'])}.",
        "",
        "## Recognition of the target",
        "",
        "| method | accuracy | mean error (cm) | median error (cm) | ms per trial |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, scores in results["methods"].items():
        lines.append(
            f"| {name} | {100 * scores['accuracy']:.1f} % | {scores['error_mean_cm']:.1f} | "
            f"{scores['error_median_cm']:.1f} | {scores['predict_ms']:.2f} |"
        )
    thesis = results["reference"]["thesis"]
    lines.append(
        f"| thesis (reference) | {100 * thesis['accuracy']:.2f} % | {thesis['error_mean_cm']:.2f}"
        " | | |"
    )
    early = {name: s["early"] for name, s in results["methods"].items() if "early" in s}
    if early:
        fractions = list(next(iter(early.values())))
        lines += [
            "",
            "## Early prediction (accuracy after a fraction of the frames)",
            "",
            "| method | " + " | ".join(f"{float(f):.0%}" for f in fractions) + " |",
            "|---|" + "---:|" * len(fractions),
        ]
        for name, scores in early.items():
            cells = " | ".join(f"{100 * scores[f]['accuracy']:.1f} %" for f in fractions)
            lines.append(f"| {name} | {cells} |")
    if results.get("synthesis"):
        lines += [
            "",
            "## Synthesis (eq. 3 error against the held-out participants, cm)",
            "",
            "| model | targets scored | PHMM | trilinear blend of means | nearest exemplar mean |",
            "|---|---:|---:|---:|---:|",
        ]
        for name, scores in results["synthesis"].items():
            lines.append(
                f"| {name} | {scores['n_targets']} | {scores['phmm_cm']:.1f} | "
                f"{scores['blend_cm']:.1f} | {scores['nearest_cm']:.1f} |"
            )
    lines += ["", f"Run time: {results['seconds']:.0f} s.", ""]
    return "\n".join(lines)
