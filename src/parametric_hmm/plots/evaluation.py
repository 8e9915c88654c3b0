"""Figures of an evaluation: raster maps, likelihood surfaces, noise curves, synthesis vs data."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ._common import (
    _cell_edges,
    _new_axes,
    _new_figure,
)

if TYPE_CHECKING:  # annotations only: matplotlib is imported where a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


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
