"""Figures. matplotlib is imported inside the functions, never at import time.

Every function draws into the ``ax=`` (one-panel figures) or the empty
``fig=`` it is given, or else builds a :class:`matplotlib.figure.Figure`
directly (no pyplot, so no global state, no backend switched and no display
needed), and returns the Figure it drew on; save it with
``figure.savefig(path)`` or show it in a notebook by leaving it as the
cell's value.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from . import gaussian

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .datasets import MovementSet
    from .parametric import ParametricHMM

__all__ = [
    "plot_loglik_surface",
    "plot_movements",
    "plot_noise_curves",
    "plot_raster_maps",
    "plot_state_gaussians",
    "plot_synthesis",
    "plot_synthesized_vs_recorded",
    "plot_trajectory_distribution",
]


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------


def _new_figure(fig, figsize):
    """``fig`` if given (it must be empty), else a new constrained-layout Figure of no window."""
    if fig is None:
        from matplotlib.figure import Figure

        return Figure(figsize=figsize, layout="constrained")
    if fig.axes:
        raise ValueError("fig must be an empty matplotlib Figure (it already has axes)")
    return fig


def _new_axes(ax, figsize):
    """``ax`` if given, else the axes of a new Figure (see :func:`_new_figure`)."""
    return _new_figure(None, figsize).add_subplot() if ax is None else ax


def _point_columns(phmm, point):
    """Column slice of one tracked point in the model's frames, and its axis count."""
    names = phmm.point_names_
    n_points = len(names) if names else max(1, phmm.n_dims // 3)
    n_axes = phmm.n_dims // n_points
    if isinstance(point, str):
        if not names:
            raise ValueError(
                f"the model has no point names (it was not trained on a MovementSet), so "
                f"point={point!r} cannot be found; pass the point's index instead, e.g. point=0."
            )
        if point not in names:
            raise ValueError(f"no point named {point!r}; the model's points are {names}.")
        index = names.index(point)
    else:
        index = int(point)
        if not 0 <= index < n_points:
            raise ValueError(f"point index {point} out of range: the model has {n_points} points.")
    if n_axes < 2:
        raise ValueError(f"the points have {n_axes} coordinate; a plane needs 2.")
    return slice(n_axes * index, n_axes * (index + 1)), n_axes


def _ellipse(mean, covariance, n_std, **style):
    """The n_std-sigma ellipse of a 2-D Gaussian, a matplotlib Ellipse patch."""
    from matplotlib.patches import Ellipse

    values, vectors = np.linalg.eigh(covariance)
    angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
    width, height = 2.0 * n_std * np.sqrt(np.maximum(values[::-1], 0.0))
    return Ellipse(tuple(mean), width, height, angle=angle, **style)


def _planar_gaussians(model, columns):
    """(n_states, 2) means and (n_states, 2, 2) marginal covariances of two columns."""
    full = gaussian.as_full(model.covars_, model.covariance_type, model.n_dims)
    picked = np.arange(model.n_dims)[columns][:2]
    return model.means_[:, picked], full[:, picked][:, :, picked]


def _nearest_exemplar(phmm, setting):
    setting = np.atleast_1d(np.asarray(setting, dtype=float))
    if setting.shape != (phmm.n_parameters,):
        raise ValueError(
            f"setting must have {phmm.n_parameters} coordinates, got shape {setting.shape}."
        )
    return int(np.argmin(np.sum((phmm.exemplar_settings_ - setting) ** 2, axis=1)))


def _nearest_sequences(movement_set, setting):
    """Indices of the sequences recorded at the setting nearest to the given one."""
    parameters = np.asarray(movement_set.parameters, dtype=float)
    distances = np.sum((parameters - np.asarray(setting, dtype=float)) ** 2, axis=1)
    return np.flatnonzero(distances == distances.min())


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------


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
        nearest = np.asarray(movement_set.parameters)[rows[0]]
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


def _cell_edges(centres):
    """Edges of the cells around increasing centres (half way between neighbours)."""
    centres = np.asarray(centres, dtype=float)
    if len(centres) == 1:
        return centres + np.array([-0.5, 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])


def plot_raster_maps(
    maps: Mapping[str, Mapping[str, ArrayLike]],
    xs: ArrayLike,
    ys: ArrayLike,
    *,
    inner: ArrayLike | None = None,
    title: str = "",
    unit: str = "cm",
    fig: Figure | None = None,
) -> Figure:
    """Heat maps of one value per raster position, side by side (paper Fig. 4 and 5 right).

    Parameters
    ----------
    maps : dict of str -> dict of str -> array of shape (n_rows, n_cols)
        Panel rows (e.g. models) to panel columns (e.g. movement types) to
        the value at each raster cell; row r is ``ys[r]``, column c is
        ``xs[c]``. NaN cells are left blank.
    xs : array of shape (n_cols,)
        x of the raster columns, metres (drawn in cm).
    ys : array of shape (n_rows,)
        y of the raster rows, metres (drawn in cm).
    inner : bool array of shape (n_rows, n_cols), optional
        Cells outlined as the inner region.
    title : str
    unit : str
        Unit of the values, for the colour bar.

    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; default: a new one.

    Returns
    -------
    matplotlib.figure.Figure
        One axes per panel with its value written in every cell, one shared
        colour scale from 0 to the largest value.
    """
    from matplotlib.patches import Rectangle

    rows = list(maps)
    columns = list(dict.fromkeys(c for row in rows for c in maps[row]))
    xs_cm, ys_cm = 100.0 * np.asarray(xs, float), 100.0 * np.asarray(ys, float)
    x_edges, y_edges = _cell_edges(xs_cm), _cell_edges(ys_cm)
    arrays = [np.asarray(maps[r][c], float) for r in rows for c in maps[r]]
    for array in arrays:
        if array.shape != (len(ys_cm), len(xs_cm)):
            raise ValueError(
                f"every map must have shape ({len(ys_cm)}, {len(xs_cm)}) = (len(ys), len(xs)), "
                f"got {array.shape}."
            )
    finite = np.concatenate([a[np.isfinite(a)] for a in arrays])
    top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    figure = _new_figure(fig, (4.6 * len(columns) + 1.0, 2.6 * len(rows) + 0.8))
    axes = figure.subplots(len(rows), len(columns), squeeze=False)
    image = None
    for i, row in enumerate(rows):
        for j, column in enumerate(columns):
            ax = axes[i, j]
            if column not in maps[row]:
                ax.set_axis_off()
                continue
            values = np.asarray(maps[row][column], float)
            image = ax.pcolormesh(x_edges, y_edges, values, vmin=0.0, vmax=top, cmap="viridis")
            for r, y in enumerate(ys_cm):
                for c, x in enumerate(xs_cm):
                    if np.isfinite(values[r, c]):
                        bright = values[r, c] > 0.6 * top
                        ax.text(
                            x,
                            y,
                            f"{values[r, c]:.1f}",
                            ha="center",
                            va="center",
                            fontsize="x-small",
                            color="black" if bright else "white",
                        )
            if inner is not None and np.any(inner):
                rr, cc = np.nonzero(np.asarray(inner, bool))
                ax.add_patch(
                    Rectangle(
                        (x_edges[cc.min()], y_edges[rr.min()]),
                        x_edges[cc.max() + 1] - x_edges[cc.min()],
                        y_edges[rr.max() + 1] - y_edges[rr.min()],
                        fill=False,
                        edgecolor="red",
                        linewidth=1.2,
                        linestyle="--",
                    )
                )
            ax.set_title(f"{row}, {column}", fontsize="medium")
            ax.set_aspect("equal")
            ax.set_xlabel("x (cm)")
            ax.set_ylabel("y (cm)")
    if image is not None:
        figure.colorbar(image, ax=axes, label=unit, shrink=0.8)
    if title:
        figure.suptitle(title)
    return figure


def plot_loglik_surface(
    xs: ArrayLike,
    ys: ArrayLike,
    loglik: ArrayLike,
    *,
    estimate: ArrayLike | None = None,
    truth: ArrayLike | None = None,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """The log-likelihood of one movement over the table, with the estimate (paper Fig. 5 left).

    Parameters
    ----------
    xs : array of shape (n_x,)
        Settings' x, metres (drawn in cm).
    ys : array of shape (n_y,)
        Settings' y, metres.
    loglik : array of shape (n_y, n_x)
        ``log P(X | model_at((xs[j], ys[i])))``, NaN outside the model's range
        (e.g. from :meth:`ParametricHMM.loglik_surface`).
    estimate, truth : array of shape (2,), optional
        The estimated and the true setting, metres, marked x and o.
    title : str

    ax : matplotlib.axes.Axes, optional
        Draw here; default: the one axes of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        One axes: the log-likelihood relative to its maximum as colours (the
        lowest 5 % of values share the darkest colour) with contour lines.
    """
    loglik = np.asarray(loglik, float)
    xs_cm, ys_cm = 100.0 * np.asarray(xs, float), 100.0 * np.asarray(ys, float)
    if loglik.shape != (len(ys_cm), len(xs_cm)):
        raise ValueError(
            f"loglik must have shape (len(ys), len(xs)) = ({len(ys_cm)}, {len(xs_cm)}), "
            f"got {loglik.shape}."
        )
    if not np.any(np.isfinite(loglik)):
        raise ValueError("loglik has no finite value: every setting was out of range.")
    relative = loglik - np.nanmax(loglik)
    low = float(np.nanpercentile(relative, 5))
    ax = _new_axes(ax, (8.0, 4.5))
    figure = ax.figure
    image = ax.pcolormesh(
        xs_cm, ys_cm, relative, vmin=low, vmax=0.0, cmap="magma", shading="nearest"
    )
    levels = np.linspace(low, 0.0, 12)[1:-1]
    ax.contour(xs_cm, ys_cm, relative, levels=levels, colors="white", linewidths=0.5)
    if truth is not None:
        ax.plot(
            *(100.0 * np.asarray(truth, float)),
            "o",
            color="cyan",
            markerfacecolor="none",
            markersize=10,
            label="true position",
        )
    if estimate is not None:
        ax.plot(
            *(100.0 * np.asarray(estimate, float)),
            "x",
            color="cyan",
            markersize=10,
            label="estimate",
        )
    figure.colorbar(image, ax=ax, label="log-likelihood - maximum (nats)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")
    if truth is not None or estimate is not None:
        ax.legend(fontsize="small", loc="upper right")
    ax.set_title(title or "log-likelihood over the table")
    return figure


def plot_noise_curves(
    sigma_cm: ArrayLike,
    classification_rate: ArrayLike,
    position_error_cm: ArrayLike,
    *,
    paper_limit_cm: float = 15.0,
    fig: Figure | None = None,
) -> Figure:
    """Classification rate and position error against tracker noise.

    Parameters
    ----------
    sigma_cm : array of shape (n_levels,)
        Standard deviation of the noise added to every coordinate, cm.
    classification_rate : array of shape (n_levels,)
        Fraction in [0, 1].
    position_error_cm : array of shape (n_levels,)
    paper_limit_cm : float or None
        Noise below which the paper saw no significant effect, drawn dashed.

    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; default: a new one.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: classification rate (%) and position error (cm) over sigma.
    """
    sigma_cm = np.asarray(sigma_cm, float)
    series = [np.asarray(classification_rate, float), np.asarray(position_error_cm, float)]
    for name, values in zip(("classification_rate", "position_error_cm"), series, strict=True):
        if values.shape != sigma_cm.shape:
            raise ValueError(
                f"{name} must have the shape of sigma_cm {sigma_cm.shape}, got {values.shape}."
            )
    figure = _new_figure(fig, (10.0, 3.8))
    rate_ax, error_ax = figure.subplots(1, 2)
    rate_ax.plot(sigma_cm, 100.0 * series[0], "o-", color="C0")
    rate_ax.set_ylabel("classification rate (%)")
    rate_ax.set_ylim(0.0, 102.0)
    error_ax.plot(sigma_cm, series[1], "o-", color="C1")
    error_ax.set_ylabel("position error (cm)")
    error_ax.set_ylim(bottom=0.0)
    for ax in (rate_ax, error_ax):
        ax.set_xlabel("noise sigma per coordinate (cm)")
        if paper_limit_cm is not None:
            ax.axvline(
                paper_limit_cm,
                color="0.5",
                linestyle="--",
                linewidth=0.8,
                label=f"paper: no effect below {paper_limit_cm:g} cm",
            )
            ax.legend(fontsize="small", loc="best")
        ax.grid(alpha=0.3)
    return figure


def plot_synthesized_vs_recorded(
    synthesized: Sequence[ArrayLike],
    recorded: Sequence[Sequence[ArrayLike]],
    point_names: Sequence[str],
    *,
    points: Sequence[str] | None = None,
    titles: Sequence[str] | None = None,
    fig: Figure | None = None,
) -> Figure:
    """Synthesized movements (bold) in 3-D beside recorded ones (thin) at the same settings.

    Parameters
    ----------
    synthesized : list of arrays of shape (n_frames, n_dims)
        One synthesis per panel, metres.
    recorded : list of lists of arrays of shape (n_frames_k, n_dims)
        The recorded movements of each panel, metres.
    point_names : sequence of str
        Names of the points, 3 columns each, in column order.
    points : sequence of str, optional
        Points to draw (default: all).
    titles : list of str, optional
        One per panel.

    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into; default: a new one.

    Returns
    -------
    matplotlib.figure.Figure
        One 3-D axes per panel (two columns), one colour per point.
    """
    names = list(point_names)
    points = names if points is None else list(points)
    missing = [p for p in points if p not in names]
    if missing:
        raise ValueError(f"no points named {missing}; the points are {names}.")
    if len(recorded) != len(synthesized):
        raise ValueError(
            f"give one list of recorded movements per synthesis: {len(synthesized)} "
            f"syntheses, {len(recorded)} lists."
        )
    n_panels = len(synthesized)
    n_cols = min(2, max(n_panels, 1))
    n_rows = -(-n_panels // n_cols)
    figure = _new_figure(fig, (5.5 * n_cols, 4.5 * n_rows))
    for k in range(n_panels):
        ax = figure.add_subplot(n_rows, n_cols, k + 1, projection="3d")
        for n, point in enumerate(points):
            columns = slice(3 * names.index(point), 3 * names.index(point) + 3)
            colour = f"C{n % 10}"
            for m, X in enumerate(recorded[k]):
                path = 100.0 * np.asarray(X, float)[:, columns]
                ax.plot(
                    *path.T,
                    color=colour,
                    linewidth=0.6,
                    alpha=0.6,
                    label=f"{point} recorded" if m == 0 else None,
                )
            path = 100.0 * np.asarray(synthesized[k], float)[:, columns]
            ax.plot(*path.T, color=colour, linewidth=2.2, label=f"{point} synthesized")
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("y (cm)")
        ax.set_zlabel("z (cm)")
        if titles is not None:
            ax.set_title(titles[k], fontsize="medium")
        if k == 0:
            ax.legend(fontsize="x-small", loc="upper left")
    return figure


# --------------------------------------------------------------------------
# Data
# --------------------------------------------------------------------------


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
    from .datasets import TABLE_REGION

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
        if table and chosen.parameters.shape[1] == 2:
            x_min, x_max, y_min, y_max = (100.0 * v for v in TABLE_REGION)
            ax.plot(
                [x_min, x_max, x_max, x_min, x_min],
                [y_min, y_min, y_max, y_max, y_min],
                [0.0] * 5,
                color="0.4",
                linewidth=1.0,
                label="table region",
            )
            settings = 100.0 * np.unique(chosen.parameters, axis=0)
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
