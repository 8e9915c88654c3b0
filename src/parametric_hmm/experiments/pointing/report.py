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

from .clock import angle_at_eye
from .methods import nearest_target
from .protocols import FoldResult, PointingData, Scored

__all__ = [
    "THESIS",
    "adaptation_trials",
    "early_scores",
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


def early_scores(scored: Scored, truth, targets) -> dict:
    """Accuracy and angle at the eye of the early predictions, per fraction of the movement.

    Returns
    -------
    dict
        fraction (written ``"0.2"``, ..., ``"1.0"``) -> ``n_trials``,
        ``accuracy``, ``angle_mean_deg``, ``angle_median_deg``.
    """
    result = {}
    for fraction, predicted in scored.early.items():
        angles = angle_at_eye(scored.eyes[fraction], predicted, truth)
        correct = nearest_target(predicted, targets) == nearest_target(truth, targets)
        result[f"{fraction:.1f}"] = {
            "n_trials": len(truth),
            "accuracy": float(correct.mean()),
            "angle_mean_deg": float(angles.mean()),
            "angle_median_deg": float(np.median(angles)),
        }
    return result


def _pooled(parts: Sequence[Scored]) -> Scored:
    return Scored(
        np.concatenate([p.test for p in parts]),
        np.concatenate([p.predictions for p in parts]),
        {f: np.concatenate([p.early[f] for p in parts]) for f in parts[0].early},
        {f: np.concatenate([p.eyes[f] for p in parts]) for f in parts[0].eyes},
    )


def method_summary(results: Sequence[FoldResult], data: PointingData) -> dict:
    """Scores of one method over all its folds (every test trial once per fold).

    Returns
    -------
    dict
        :func:`score_predictions` of all folds pooled, plus
        ``per_participant`` (accuracy and mean error per test participant),
        ``early_movement`` (:func:`early_scores`, if the method predicts
        early), ``adapted`` (level ``"5"``, ``"10"``, ``"all"`` -> the
        short scores of the trials not adapted on, ``per_participant``,
        its own ``early_movement`` and ``adapt_seconds``, the median time
        of one adaptation; ``"all"`` scores every trial: transductive),
        ``predict_ms`` (median over folds of the per-fold median time of
        one prediction), ``fit_seconds`` (mean per fold) and
        ``not_converged`` (ConvergenceWarnings while fitting, all folds).
    """
    summary = _scores(_pooled([r.scored for r in results]), data)
    levels = results[0].adapted or {}
    if levels:
        summary["adapted"] = {}
        for level in levels:
            scored = _pooled([r.adapted[level].scored for r in results])
            scores = _scores(scored, data)
            summary["adapted"][str(level)] = {
                **_short(scores),
                "per_participant": scores["per_participant"],
                **({"early_movement": scores["early_movement"]} if scored.early else {}),
                "adapt_seconds": float(np.median([r.adapted[level].seconds for r in results])),
                "transductive": level == "all",
            }
    summary["predict_ms"] = float(np.median([r.predict_ms for r in results]))
    summary["fit_seconds"] = float(np.mean([r.fit_seconds for r in results]))
    summary["not_converged"] = int(sum(r.not_converged for r in results))
    return summary


def _scores(scored: Scored, data: PointingData) -> dict:
    truth = data.movements.settings[scored.test]
    targets = data.targets
    summary = score_predictions(scored.predictions, truth, targets)
    subjects = data.subjects[scored.test]
    summary["per_participant"] = {
        pid: _short(
            score_predictions(scored.predictions[subjects == pid], truth[subjects == pid], targets)
        )
        for pid in data.participants
        if np.any(subjects == pid)
    }
    if scored.early:
        summary["early_movement"] = early_scores(scored, truth, targets)
    return summary


def adaptation_trials(fold_results: Mapping[str, Sequence[FoldResult]]) -> dict:
    """level -> person -> the trial ids adapted on (the same for every adapting method)."""
    trials: dict = {}
    for results in fold_results.values():
        for result in results:
            for level, adapted in (result.adapted or {}).items():
                trials.setdefault(str(level), {}).update(adapted.trials)
    return trials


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
    """``predictions.csv``: ``method, adapt, participant, trial, x, y, z``.

    One row per method, test trial and adaptation level: ``adapt`` is 0
    (no adaptation), k (adapted on the person's first k trials; the row is
    one of the others) or ``all`` (adapted on all of them, transductive).
    ``trial`` is the dataset's trial id; x, y, z the predicted position from
    the complete trial in the capture's frame, metres.
    """
    path = Path(path)
    subjects = data.subjects
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["method", "adapt", "participant", "trial", "x", "y", "z"])
        for name, results in fold_results.items():
            for result in results:
                levels = [(0, result.scored)]
                levels += [(level, a.scored) for level, a in (result.adapted or {}).items()]
                for level, scored in levels:
                    for k, position in zip(scored.test, scored.predictions, strict=True):
                        writer.writerow(
                            [
                                name,
                                level,
                                subjects[k],
                                int(data.trials[k]),
                                *(f"{v:.4f}" for v in position),
                            ]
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
    early = {
        name: s["early_movement"] for name, s in results["methods"].items() if "early_movement" in s
    }
    if early:
        fractions = list(next(iter(early.values())))
        lines += [
            "",
            "## Early prediction on the movement's clock",
            "",
            "Median angle at the eye between the predicted and the true target (degrees), "
            "then accuracy, at fractions of the way from onset to the end of the reach.",
            "",
            "| method | " + " | ".join(f"{float(f):.0%}" for f in fractions) + " |",
            "|---|" + "---:|" * len(fractions),
        ]
        for name, scores in early.items():
            cells = " | ".join(
                f"{scores[f]['angle_median_deg']:.1f}° ({100 * scores[f]['accuracy']:.0f} %)"
                for f in fractions
            )
            lines.append(f"| {name} | {cells} |")
    adapted = {name: s["adapted"] for name, s in results["methods"].items() if "adapted" in s}
    if adapted:
        levels = list(next(iter(adapted.values())))
        lines += [
            "",
            "## Adapted to each test person without labels",
            "",
            "Accuracy and mean error (cm) on the person's other trials after adapting on "
            "their first k unlabelled trials (`all`: on every trial, scored on all: "
            "transductive); 0: no adaptation.",
            "",
            "| method | 0 | " + " | ".join(levels) + " |",
            "|---|---:|" + "---:|" * len(levels),
        ]
        for name, scores in adapted.items():
            plain = results["methods"][name]
            cells = " | ".join(
                f"{100 * scores[k]['accuracy']:.1f} % / {scores[k]['error_mean_cm']:.0f}"
                for k in levels
            )
            lines.append(
                f"| {name} | {100 * plain['accuracy']:.1f} % / {plain['error_mean_cm']:.0f} | "
                f"{cells} |"
            )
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
    if results.get("recommended"):
        lines += ["", f"Recommended: {results['recommended']}."]
    lines += ["", f"Run time: {results['seconds']:.0f} s.", ""]
    return "\n".join(lines)
