"""Summaries, the Markdown tables and the figures of the LASA benchmark."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from parametric_hmm.experiments.lasa.benchmark import RECOGNIZERS, FoldScore
from parametric_hmm.experiments.lasa.scores import _groups

EXAMPLE_SHAPES = ("Angle", "Sshape", "Multi_Models_1", "heee")
"""Shapes drawn in the example figure (when they are part of the run)."""


def summarize(scores: Sequence[FoldScore]) -> dict[str, dict]:
    """Per-method mean/median RMSE and DTW error over all folds and per shape.

    Returns
    -------
    dict
        ``{method: {"rmse_mean", "rmse_median", "dtw_mean", "dtw_median",
        "n_folds", "per_shape": {shape: {"rmse_mean", "rmse_median",
        "dtw_mean"}}}}``, data units.
    """
    summary: dict[str, dict] = {}
    for method in dict.fromkeys(score.method for score in scores):
        mine = [score for score in scores if score.method == method]
        per_shape = {}
        for shape in dict.fromkeys(score.shape for score in mine):
            rmse = [score.rmse for score in mine if score.shape == shape]
            dtw = [score.dtw for score in mine if score.shape == shape]
            per_shape[shape] = {
                "rmse_mean": float(np.mean(rmse)),
                "rmse_median": float(np.median(rmse)),
                "dtw_mean": float(np.mean(dtw)),
            }
        rmse = [score.rmse for score in mine]
        dtw = [score.dtw for score in mine]
        summary[method] = {
            "rmse_mean": float(np.mean(rmse)),
            "rmse_median": float(np.median(rmse)),
            "dtw_mean": float(np.mean(dtw)),
            "dtw_median": float(np.median(dtw)),
            "n_folds": len(mine),
            "per_shape": per_shape,
        }
    return summary


def markdown_report(summary: Mapping[str, dict], classification: Mapping | None = None) -> str:
    """The result tables in Markdown: overall, per shape, and recognition."""
    methods = list(summary)
    lines = [
        "| method | RMSE mean | RMSE median | DTW error mean | DTW error median |",
        "|---|---:|---:|---:|---:|",
    ]
    for method in methods:
        entry = summary[method]
        lines.append(
            f"| {method} | {entry['rmse_mean']:.2f} | {entry['rmse_median']:.2f} "
            f"| {entry['dtw_mean']:.2f} | {entry['dtw_median']:.2f} |"
        )
    shapes = list(summary[methods[0]]["per_shape"]) if methods else []
    lines += ["", "Mean RMSE per shape (best in bold):", ""]
    lines.append("| shape | " + " | ".join(methods) + " |")
    lines.append("|---|" + "---:|" * len(methods))
    for shape in shapes:
        values = [summary[method]["per_shape"][shape]["rmse_mean"] for method in methods]
        best = int(np.argmin(values))
        cells = [f"**{v:.2f}**" if k == best else f"{v:.2f}" for k, v in enumerate(values)]
        lines.append(f"| {shape} | " + " | ".join(cells) + " |")
    if classification is not None:
        lines += [
            "",
            "| classifier | accuracy | start error mean | start error median |",
            "|---|---:|---:|---:|",
        ]
        for key in RECOGNIZERS:
            entry = classification[key]
            lines.append(
                f"| MovementRecognizer, observation_noise={entry['observation_noise']:g} mm "
                f"| {entry['accuracy']:.1%} | {entry['start_error_mean']:.2f} "
                f"| {entry['start_error_median']:.2f} |"
            )
        lines.append(f"| 1-NN DTW | {classification['nn_dtw']['accuracy']:.1%} | n/a | n/a |")
    return "\n".join(lines) + "\n"


def plot_rmse_per_shape(summary: Mapping[str, dict], *, ax=None):
    """Bars of every method's mean leave-one-out RMSE per shape.

    Parameters
    ----------
    summary : mapping
        As returned by :func:`summarize`.
    ax : matplotlib.axes.Axes, optional
        Draw here; default: the axes of a new figure that belongs to no
        pyplot window (save it with ``ax.figure.savefig``).

    Returns
    -------
    matplotlib.axes.Axes
    """
    methods = list(summary)
    shapes = list(summary[methods[0]]["per_shape"])
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(max(6.0, 0.55 * len(shapes) + 2.0), 4.5)).subplots()
    width = 0.8 / len(methods)
    x = np.arange(len(shapes))
    for k, method in enumerate(methods):
        values = [summary[method]["per_shape"][shape]["rmse_mean"] for shape in shapes]
        ax.bar(x + (k - (len(methods) - 1) / 2) * width, values, width, label=method)
    ax.set_xticks(x, shapes, rotation=70, ha="right")
    ax.set_ylabel("leave-one-out RMSE, mean over demos [mm]")
    ax.set_title("LASA: synthesis of a held-out demonstration from its start")
    ax.legend(ncols=len(methods), fontsize="small")
    return ax


def plot_examples(movement_set, syntheses, *, fig=None):
    """Held-out demonstrations with every method's synthesis, one panel per fold.

    Parameters
    ----------
    movement_set : MovementSet
        The LASA demonstrations.
    syntheses : dict
        ``{(shape, held_out): {method: trajectory}}``, as returned by
        :func:`run_synthesis` with ``keep``.
    fig : matplotlib.figure.Figure, optional
        Draw into this (empty) figure; default: a new one that belongs to no
        pyplot window.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    groups = _groups(movement_set)
    keys = sorted(syntheses)
    columns = min(len(keys), 2)
    rows = -(-len(keys) // columns)
    fig = Figure(figsize=(5.5 * columns, 5.0 * rows)) if fig is None else fig
    axes = fig.subplots(rows, columns, squeeze=False)
    for ax, (label, held_out) in zip(axes.flat, keys, strict=False):
        indices = groups[label]
        for position, index in enumerate(indices):
            demo = np.asarray(movement_set.sequences[index])
            if position != held_out:
                ax.plot(demo[:, 0], demo[:, 1], color="0.8", lw=1)
        reference = np.asarray(movement_set.sequences[indices[held_out]])
        ax.plot(reference[:, 0], reference[:, 1], color="k", lw=2.5, label="held-out demo")
        for method, trajectory in syntheses[(label, held_out)].items():
            ax.plot(trajectory[:, 0], trajectory[:, 1], lw=1.3, label=method)
        ax.plot(*reference[0], "ko")
        ax.set_title(f"{label}, demo {held_out} held out")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="small")
    return fig
