"""Figures of a pointing benchmark run (matplotlib, imported when drawing)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["plot_early", "plot_error_per_target", "plot_synthesis_example"]

_FINGER = slice(0, 3)  # the index finger's columns in the capture's point order


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_error_per_target(per_target: list, path, title: str) -> Path:
    """Mean error (cm) and accuracy of every target, one 3 x 3 panel per depth z.

    ``per_target``: the ``per_target`` list of
    :func:`~parametric_hmm.experiments.pointing.report.score_predictions`.
    """
    plt = _pyplot()
    targets = np.array([row["target"] for row in per_target])
    xs, ys, zs = (np.unique(targets[:, k]) for k in range(3))
    errors = np.array([row["error_mean_cm"] for row in per_target])
    figure, axes = plt.subplots(1, len(zs), figsize=(3.4 * len(zs), 3.4), squeeze=False)
    vmax = max(float(errors.max()), 1.0)
    for ax, z in zip(axes[0], zs, strict=True):
        grid = np.full((len(ys), len(xs)), np.nan)
        for row, target in zip(per_target, targets, strict=True):
            if target[2] != z:
                continue
            i, j = int(np.searchsorted(ys, target[1])), int(np.searchsorted(xs, target[0]))
            grid[i, j] = row["error_mean_cm"]
            ax.text(
                j,
                i,
                f"{row['error_mean_cm']:.0f} cm\n{100 * row['accuracy']:.0f} %",
                ha="center",
                va="center",
                fontsize=8,
            )
        image = ax.imshow(grid, origin="lower", cmap="viridis_r", vmin=0, vmax=vmax)
        ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs])
        ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys])
        ax.set_xlabel("x (m)")
        ax.set_title(f"z = {z:g} m ahead")
    axes[0][0].set_ylabel("height y (m)")
    figure.colorbar(image, ax=axes[0].tolist(), label="mean error (cm)", shrink=0.8)
    figure.suptitle(title, fontsize=10)
    figure.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(figure)
    return Path(path)


def plot_early(early: Mapping[str, Mapping[str, dict]], path) -> Path:
    """Median angle at the eye against the fraction of the movement seen, one line per method."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(5.0, 3.6))
    for name, scores in early.items():
        fractions = [float(f) for f in scores]
        ax.plot(
            [100 * f for f in fractions],
            [s["angle_median_deg"] for s in scores.values()],
            marker="o",
            label=name,
        )
    ax.set_xlabel("movement seen (% from onset to end of the reach)")
    ax.set_ylabel("median angle at the eye (degrees)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    figure.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(figure)
    return Path(path)


def plot_synthesis_example(example: Mapping, path, title: str) -> Path:
    """The index finger's path: recorded trials of a held-out person vs the syntheses."""
    plt = _pyplot()
    figure, axes = plt.subplots(1, 2, figsize=(8.0, 3.6))
    views = (((2, 1), "z ahead (m)", "height y (m)"), ((0, 2), "x (m)", "z ahead (m)"))
    for ax, ((a, b), xlabel, ylabel) in zip(axes, views, strict=True):
        for k, X in enumerate(example["recorded"]):
            ax.plot(
                X[:, _FINGER][:, a],
                X[:, _FINGER][:, b],
                color="0.6",
                lw=1,
                label="recorded (held-out person)" if k == 0 else None,
            )
        for key, colour in (("phmm", "C0"), ("blend", "C1")):
            Y = example[key][:, _FINGER]
            ax.plot(
                Y[:, a],
                Y[:, b],
                color=colour,
                lw=2,
                label="PHMM synthesis" if key == "phmm" else "trilinear blend of means",
            )
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    target = np.asarray(example["target"])
    figure.suptitle(
        f"{title}: target ({target[0]:g}, {target[1]:g}, {target[2]:g}) m, "
        f"participant {example['participant']}",
        fontsize=10,
    )
    figure.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(figure)
    return Path(path)
