"""Figures of data: the paths of a MovementSet's points."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ._common import (
    _new_figure,
)

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.figure import Figure

    from ..datasets import MovementSet


def plot_movements(
    movement_set: MovementSet,
    *,
    points: str | Sequence[str] = ("index_tip",),
    labels: Sequence[str] | None = None,
    table: bool = True,
    fig: Figure | None = None,
) -> Figure:
    """The 3-D paths of chosen points, one panel per movement type.

    Parameters
    ----------
    movement_set : MovementSet
        Movements with 3-D points, metres.
    points : sequence of str, default ("index_tip",)
        Points to draw, one colour each.
    labels : sequence of str, optional
        Movement types to draw, one panel each (default: all, in order of
        appearance).
    table : bool, default True
        Also draw the table region (``datasets.TABLE_REGION``) and the
        settings of the sequences on the table plane (z = 0), when the
        settings are table-top (x, y).

    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; default: a new one.

    Returns
    -------
    matplotlib.figure.Figure
        One 3-D axes per label, in centimetres.
    """
    from ..datasets import TABLE_REGION

    if movement_set.n_axes != 3:
        raise ValueError(f"plot_movements draws 3-D points (got {movement_set.n_axes} per point)")
    points = [points] if isinstance(points, str) else list(points)
    columns = [movement_set.point_columns(point) for point in points]
    present = list(dict.fromkeys(movement_set.labels))
    labels = present if labels is None else list(labels)
    absent = [label for label in labels if label not in present]
    if absent or not labels:
        raise ValueError(f"no movements labelled {absent}; the labels are {present}")
    figure = _new_figure(fig, (5.5 * len(labels), 4.8))
    for k, label in enumerate(labels):
        chosen = movement_set.select(label=label)
        ax = figure.add_subplot(1, len(labels), k + 1, projection="3d")
        for n, (point, cols) in enumerate(zip(points, columns, strict=True)):
            for m, X in enumerate(chosen):
                path = 100.0 * X[:, cols]
                ax.plot(
                    *path.T,
                    color=f"C{n % 10}",
                    linewidth=0.7,
                    alpha=0.7,
                    label=point if m == 0 else None,
                )
        if table and chosen.settings.shape[1] == 2:
            x_min, x_max, y_min, y_max = (100.0 * v for v in TABLE_REGION)
            ax.plot(
                [x_min, x_max, x_max, x_min, x_min],
                [y_min, y_min, y_max, y_max, y_min],
                [0.0] * 5,
                color="0.4",
                linewidth=1.0,
                label="table region",
            )
            settings = 100.0 * np.unique(chosen.settings, axis=0)
            ax.scatter(
                settings[:, 0],
                settings[:, 1],
                np.zeros(len(settings)),
                color="black",
                s=8,
                label="settings",
            )
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("y (cm)")
        ax.set_zlabel("z (cm)")
        ax.set_title(f"{label}: {len(chosen)} movements", fontsize="medium")
        if k == 0:
            ax.legend(fontsize="x-small", loc="upper left")
    return figure
