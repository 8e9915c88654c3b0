"""Scores, files and figures of a grasp benchmark run.

A prediction is a cube edge (m); its class is the nearest size, scored by
3-class accuracy against the trial's size. The run is written as
``results.json``, ``predictions.csv``, ``report.md``, ``accuracy.png``
(accuracy against the fraction of the reach) and ``confusion.png``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from parametric_hmm.datasets.reach_to_grasp import REACH_TO_GRASP_EDGES

from .data import FRACTIONS, SIZES, nearest_size

__all__ = ["PUBLISHED", "summarize", "write_outputs"]

PUBLISHED = {
    "all-in (people mixed), workspace-dependent features": [68.4, 81.5, 87.3, 91.3, 94.3],
    "one-out (leave-one-participant-out over 8), workspace-independent": [
        48.9, 61.3, 66.6, 63.8, 67.1,
    ],
}  # fmt: skip
"""Accuracy (%) at 20..100 % of the reach published by Dagioglou et al. 2022; quoted."""


def _accuracy(rows, data) -> float | None:
    if not rows:
        return None
    hits = [nearest_size(edge) == data.sizes[k] for k, _, _, edge in rows]
    return round(float(np.mean(hits)), 4)


def _level(rows, data) -> dict:
    """accuracy (at 1.0) and early_movement.<fraction>.accuracy of prediction rows."""
    early = {
        f"{f:.1f}": {"accuracy": _accuracy([r for r in rows if r[1] == f], data)} for f in FRACTIONS
    }
    return {"accuracy": early["1.0"]["accuracy"], "early_movement": early}


def _method(rows, seconds, data, estimates_edge) -> dict:
    plain = [r for r in rows if r[2] == "0"]
    summary = _level(plain, data)
    final = [r for r in plain if r[1] == 1.0]
    summary["per_participant"] = {
        p: {"accuracy": _accuracy([r for r in final if data.participants[r[0]] == p], data)}
        for p in dict.fromkeys(data.participants[[r[0] for r in final]])
    }
    if estimates_edge:
        errors = [abs(edge - REACH_TO_GRASP_EDGES[data.sizes[k]]) for k, _, _, edge in final]
        summary["size_error_mean_mm"] = round(1000 * float(np.mean(errors)), 2)
    summary["predict_ms"] = round(1000 * float(np.median(seconds)), 3)
    adapted = {level: _level([r for r in rows if r[2] == level], data) for level in ("all", "10")}
    if any(r[2] != "0" for r in rows):
        summary["adapted"] = adapted
    summary["confusion"] = _confusion(final, data)
    return summary


def _confusion(rows, data) -> list:
    """Counts, rows = true size S, M, L, columns = predicted."""
    matrix = np.zeros((3, 3), dtype=int)
    for k, _, _, edge in rows:
        matrix[SIZES.index(data.sizes[k]), SIZES.index(nearest_size(edge))] += 1
    return matrix.tolist()


def summarize(data, folds, names, done, *, protocol, quick) -> dict:
    """The ``results.json`` content of a run (without ``recommended``)."""
    from .benchmark import METHODS
    from .methods import GraspPHMM

    methods, draws = {}, {}
    for name in names:
        rows = [row for _, n, r, _, _ in done if n == name for row in r]
        seconds = [s for _, n, _, sec, _ in done if n == name for s in sec]
        sample = METHODS[name]()
        methods[name] = _method(rows, seconds, data, isinstance(sample, GraspPHMM))
        methods[name]["told_fraction"] = sample.told_fraction
        for _, n, _, _, fold_draws in done:
            if n == name:
                draws.update(fold_draws)
    return {
        "protocol": protocol,
        "quick": quick,
        "folds": [fold.name for fold in folds],
        "n_trials": int(sum(len(fold.test) for fold in folds)),
        "fractions": [f"{f:.1f}" for f in FRACTIONS],
        "methods": methods,
        "adaptation_trials": {"10": draws},
        "published": PUBLISHED,
    }


def write_outputs(out: Path, results, data, done) -> None:
    """``results.json``, ``predictions.csv``, ``report.md`` and the figures into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    with (out / "predictions.csv").open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(["method", "participant", "file", "fraction", "adapt", "size_m"])
        for _, name, rows, _, _ in done:
            for k, fraction, level, edge in rows:
                writer.writerow([name, data.participants[k], data.files[k], fraction, level,
                                 f"{edge:.5f}"])  # fmt: skip
    (out / "report.md").write_text(markdown_report(results), encoding="utf-8")
    _figures(out, results)


def _percent(value) -> str:
    return "—" if value is None else f"{100 * value:.1f}"


def markdown_report(results) -> str:
    """The run's tables as Markdown."""
    head = "| method | " + " | ".join(f"{float(f):.0%}" for f in results["fractions"])
    lines = [f"# Grasp benchmark ({results['protocol']}, folds {', '.join(results['folds'])})",
             "", "Accuracy (%) at fractions of the published reach window, 3 sizes.", "",
             head + " | size error (mm) | predict (ms) |",
             "|---" + "|---:" * (len(results["fractions"]) + 2) + "|"]  # fmt: skip
    for name, m in results["methods"].items():
        label = name + (" (told f)" if m["told_fraction"] else "")
        cells = [_percent(m["early_movement"][f]["accuracy"]) for f in results["fractions"]]
        error = m.get("size_error_mean_mm", "—")
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {error} | {m['predict_ms']} |")
        for level, entry in m.get("adapted", {}).items():
            cells = [_percent(entry["early_movement"][f]["accuracy"]) for f in results["fractions"]]
            lines.append(f"| {name}, adapted ({level}) | " + " | ".join(cells) + " | | |")
    lines += [
        "",
        "Published (Dagioglou et al. 2022, quoted):",
        "",
        "| split | 20 % | 40 % | 60 % | 80 % | 100 % |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    lines += [f"| {k} | " + " | ".join(f"{v:.1f}" for v in vs) + " |"
              for k, vs in results["published"].items()]  # fmt: skip
    synthesis = results.get("synthesis")
    if synthesis and synthesis["mean"]:
        lines += ["", f"Synthesis of M from S and L ({synthesis['frame']}): error, "
                  f"{synthesis['units']}", "", "| | PHMM | average of S and L | nearest (L) |",
                  "|---|---:|---:|---:|"]  # fmt: skip
        for who, e in [*synthesis["per_participant"].items(), ("mean", synthesis["mean"])]:
            lines.append(f"| {who} | {e['phmm']} | {e['average_s_l']} | {e['nearest_exemplar']} |")
    return "\n".join(lines) + "\n"


def _figures(out: Path, results) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fractions = [float(f) for f in results["fractions"]]
    figure, ax = plt.subplots(figsize=(6, 4))
    for name, m in results["methods"].items():
        values = [m["early_movement"][f]["accuracy"] for f in results["fractions"]]
        ax.plot(fractions, values, marker="o", label=name)
    ax.set_xlabel("fraction of the reach")
    ax.set_ylabel("accuracy (3 sizes)")
    ax.legend(fontsize=7)
    figure.savefig(out / "accuracy.png", dpi=90, bbox_inches="tight")
    plt.close(figure)
    names = list(results["methods"])
    figure, axes = plt.subplots(1, len(names), figsize=(2.6 * len(names), 2.6), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        ax.imshow(results["methods"][name]["confusion"], cmap="Blues")
        ax.set_xticks(range(3), SIZES)
        ax.set_yticks(range(3), SIZES)
        ax.set_title(name, fontsize=7)
    figure.savefig(out / "confusion.png", dpi=90, bbox_inches="tight")
    plt.close(figure)
