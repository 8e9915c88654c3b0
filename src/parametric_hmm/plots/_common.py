"""What the figure modules share: new figures and axes, point columns, ellipses, exemplars."""

from __future__ import annotations

import numpy as np

from .._core import gaussian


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
    if setting.shape != (phmm.n_setting_dims,):
        raise ValueError(
            f"setting must have {phmm.n_setting_dims} coordinates, got shape {setting.shape}."
        )
    return int(np.argmin(np.sum((phmm.exemplar_settings_ - setting) ** 2, axis=1)))


def _nearest_sequences(movement_set, setting):
    """Indices of the sequences recorded at the setting nearest to the given one."""
    parameters = np.asarray(movement_set.settings, dtype=float)
    distances = np.sum((parameters - np.asarray(setting, dtype=float)) ** 2, axis=1)
    return np.flatnonzero(distances == distances.min())


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------


def _cell_edges(centres):
    """Edges of the cells around increasing centres (half way between neighbours)."""
    centres = np.asarray(centres, dtype=float)
    if len(centres) == 1:
        return centres + np.array([-0.5, 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])
