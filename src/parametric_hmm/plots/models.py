"""Figures of a model: state Gaussians, synthesis, the trajectory distribution."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ._common import (
    _ellipse,
    _nearest_exemplar,
    _nearest_sequences,
    _new_axes,
    _new_figure,
    _planar_gaussians,
    _point_columns,
)

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..datasets import MovementSet
    from ..parametric.model import ParametricHMM


def plot_state_gaussians(
    phmm: ParametricHMM,
    movement_set: MovementSet | None = None,
    point: str | int = "index_tip",
    setting: ArrayLike | None = None,
    *,
    n_std: float = 2.0,
    ax: Axes | None = None,
) -> Figure:
    """State Gaussians of the global and exemplar models over the hand paths (paper Fig. 2).

    Every state is drawn as the ``n_std``-sigma ellipse (default 2 sigma) of
    its Gaussian's marginal on the first two coordinates of ``point`` (the
    table plane x-y for motion capture), with its mean as a dot and the
    means of one model joined in state order: the global model dashed black,
    each exemplar model in its own colour.

    Parameters
    ----------
    phmm : ParametricHMM
        A fitted model.
    movement_set : MovementSet, optional
        Movements of this type (e.g. the training set) whose paths of
        ``point`` are drawn underneath, thin grey.
    point : str or int
        Name of the tracked point (the model's ``point_names_``) or its index.
    setting : array of shape (d,), optional
        Draw only the exemplar nearest to this setting (and, from
        ``movement_set``, only the movements recorded at the setting nearest
        to it); by default every exemplar and every movement.
    n_std : float
        Ellipse size in standard deviations.

    ax : matplotlib.axes.Axes, optional
        Draw here; default: the one axes of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        One axes; ``n_states`` ellipses per model drawn.
    """
    columns, _ = _point_columns(phmm, point)
    exemplars = (
        range(len(phmm.exemplar_models_)) if setting is None else [_nearest_exemplar(phmm, setting)]
    )
    ax = _new_axes(ax, (7.0, 5.0))
    figure = ax.figure
    if movement_set is not None:
        rows = (
            range(len(movement_set))
            if setting is None
            else _nearest_sequences(movement_set, phmm.exemplar_settings_[exemplars[0]])
        )
        for k in rows:
            path = movement_set[k][:, columns]
            ax.plot(path[:, 0], path[:, 1], color="0.7", linewidth=0.6, zorder=1)
    models = [("global", phmm.global_model_, "black", "--")]
    colours = [f"C{i % 10}" for i in range(len(phmm.exemplar_models_))]
    settings_text = [np.array2string(s, precision=3) for s in phmm.exemplar_settings_]
    models += [
        (f"exemplar {settings_text[e]}", phmm.exemplar_models_[e], colours[e], "-")
        for e in exemplars
    ]
    for label, model, colour, style in models:
        means, covariances = _planar_gaussians(model, columns)
        for mean, covariance in zip(means, covariances, strict=True):
            ax.add_patch(
                _ellipse(
                    mean,
                    covariance,
                    n_std,
                    fill=False,
                    edgecolor=colour,
                    linestyle=style,
                    linewidth=0.8,
                    zorder=2,
                )
            )
        ax.plot(
            means[:, 0],
            means[:, 1],
            style,
            color=colour,
            marker=".",
            linewidth=0.8,
            label=label,
            zorder=3,
        )
    name = point if isinstance(point, str) else f"point {point}"
    ax.set_title(f"State Gaussians of {name}: {n_std:g}-sigma ellipses of the x-y marginals")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.legend(fontsize="small", loc="best")
    return figure


def plot_synthesis(
    phmm: ParametricHMM,
    p: ArrayLike,
    movement_set: MovementSet | None = None,
    point: str | int = "index_tip",
    *,
    clip: bool = False,
    fig: Figure | None = None,
) -> Figure:
    """A synthesized movement beside the real ones recorded nearest to its setting.

    Left: the path of ``point`` in the plane of its first two coordinates
    (table plane x-y). Right: its last coordinate (height z for 3-D points)
    over time, with the synthesis' 1-sigma band from the state covariances.
    The synthesis is bold black, real movements thin in colour.

    Parameters
    ----------
    phmm : ParametricHMM
        A fitted model.
    p : array of shape (d,)
        Setting to synthesize at, in the units of the training parameters.
    movement_set : MovementSet, optional
        Real movements; those recorded at the setting nearest to ``p`` are
        drawn for comparison.
    point : str or int
        Name of the tracked point (the model's ``point_names_``) or its index.
    clip : bool
        As for :meth:`ParametricHMM.synthesize`.

    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; default: a new one.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: the plane, and the last coordinate over time (seconds when
        the training frame rate is known, else frames).
    """
    columns, n_axes = _point_columns(phmm, point)
    trajectory, std = phmm.synthesize(p, return_std=True, clip=clip)
    path, band = trajectory[:, columns], std[:, columns]
    rate = phmm.rate_
    unit = "s" if rate else "frame"

    def times(n_frames, frame_rate):
        return np.arange(n_frames) / frame_rate if frame_rate else np.arange(n_frames)

    figure = _new_figure(fig, (11.0, 4.5))
    plane, height = figure.subplots(1, 2)
    title = f"synthesis at {np.array2string(np.atleast_1d(np.asarray(p, float)), precision=3)}"
    if movement_set is not None:
        rows = _nearest_sequences(movement_set, np.atleast_1d(np.asarray(p, dtype=float)))
        nearest = np.asarray(movement_set.settings)[rows[0]]
        rates = movement_set.rates
        for n, k in enumerate(rows):
            real = movement_set[k][:, columns]
            label = "recorded" if n == 0 else None
            colour = f"C{n % 10}"
            plane.plot(real[:, 0], real[:, 1], color=colour, linewidth=0.8, label=label)
            height.plot(
                times(len(real), rates[k] if rate else None),
                real[:, -1],
                color=colour,
                linewidth=0.8,
                label=label,
            )
        title += f" beside {len(rows)} recorded at {np.array2string(nearest, precision=3)}"
    t = times(len(path), rate)
    plane.plot(path[:, 0], path[:, 1], color="black", linewidth=2.0, label="synthesized")
    height.plot(t, path[:, -1], color="black", linewidth=2.0, label="synthesized")
    height.fill_between(
        t,
        path[:, -1] - band[:, -1],
        path[:, -1] + band[:, -1],
        color="black",
        alpha=0.15,
        linewidth=0,
        label="±1 sigma",
    )
    axis_names = "xyz" if n_axes == 3 else [f"axis {k}" for k in range(n_axes)]
    plane.set_xlabel(axis_names[0])
    plane.set_ylabel(axis_names[1])
    plane.set_aspect("equal", adjustable="datalim")
    height.set_xlabel(f"time ({unit})")
    height.set_ylabel(axis_names[-1])
    plane.legend(fontsize="small", loc="best")
    height.legend(fontsize="small", loc="best")
    name = point if isinstance(point, str) else f"point {point}"
    figure.suptitle(f"{name}: {title}")
    return figure


def plot_trajectory_distribution(
    phmm, p, *, start=None, point="index_tip", n_samples=5, random_state=0, clip=False
):
    """The trajectory distribution at p: mean, ±2 sigma band and samples of one point.

    One row without conditioning and, with ``start``, a second row
    conditioned on it (:meth:`ParametricHMM.synthesize`,
    :meth:`ParametricHMM.sample_trajectories`); one column per coordinate of
    ``point`` over time.

    Parameters
    ----------
    phmm : ParametricHMM
    p : array of shape (d,)
    start : array of shape (n_dims,), optional
        First frame to condition on (NaN where free).
    point : str or int
    n_samples : int
    random_state : int, optional
    clip : bool

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    columns, n_axes = _point_columns(phmm, point)
    rows = [("free", None)] + ([("conditioned on the start", start)] if start is not None else [])
    figure = Figure(figsize=(4.0 * n_axes, 3.2 * len(rows)), layout="constrained")
    axes = np.atleast_2d(figure.subplots(len(rows), n_axes, sharex=True))
    axis_names = "xyz" if n_axes == 3 else [f"axis {k}" for k in range(n_axes)]
    for row, (title, first) in zip(axes, rows, strict=True):
        mean, std = phmm.synthesize(p, start=first, return_std=True, clip=clip)
        draws = phmm.sample_trajectories(
            p, n_samples, start=first, random_state=random_state, clip=clip
        )
        t = np.arange(len(mean)) / phmm.rate_ if phmm.rate_ else np.arange(len(mean))
        for k, (ax, column) in enumerate(zip(row, range(columns.start, columns.stop), strict=True)):
            centre, band = 100.0 * mean[:, column], 200.0 * std[:, column]
            ax.fill_between(
                t,
                centre - band,
                centre + band,
                color="C0",
                alpha=0.2,
                linewidth=0,
                label="±2 sigma",
            )
            for n, draw in enumerate(draws):
                ax.plot(
                    t,
                    100.0 * draw[:, column],
                    color="C1",
                    linewidth=0.7,
                    label="samples" if n == 0 else None,
                )
            ax.plot(t, centre, color="black", linewidth=1.8, label="mean")
            if first is not None and np.isfinite(first[column]):
                ax.plot(t[0], 100.0 * first[column], "o", color="C3", label="start")
            ax.set_title(f"{title}: {axis_names[k]}", fontsize="medium")
            ax.set_ylabel("cm")
        row[0].legend(fontsize="small", loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)" if phmm.rate_ else "frame")
    name = point if isinstance(point, str) else f"point {point}"
    figure.suptitle(f"{name} at {np.array2string(np.asarray(p, float), precision=3)}")
    return figure


# --------------------------------------------------------------------------
# Evaluation figures (the paper's Fig. 4 and 5, noise curves)
# --------------------------------------------------------------------------
