"""The Gauss-Newton setting search on a grid (the ``"gauss-newton"`` strategy).

:func:`gauss_newton_on_grid` takes Gauss-Newton steps of each evaluation's
weight model over the current cell, crosses a cell face only where the
gradient points across it from both sides, and hands a misjudged step over
to :func:`~.box.box_search` in the cell (see
:mod:`~parametric_hmm.search.setting_search`). :func:`raster_maximum` gives
its start.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..layouts.base import Interpolation
from .box import box_search
from .cell_model import cell_step, gauss_newton_curvature, secant_update

if TYPE_CHECKING:
    from .setting_search import WeightModel

__all__ = ["gauss_newton_on_grid", "raster_maximum"]


_RASTER_PER_CELL = 8
"""Start raster of the Gauss-Newton search: points per cell and axis."""
_MIN_GAIN = 1e-4
"""Stop when the model predicts less gain than this (nats)."""
_TRUST = 0.75
"""A step realising less than this fraction of its predicted gain is misjudged (the
trust-region convention for a very successful step; on the simulator's test movements
it saves passes for a poorly fitting type against 0.5, and none for the own type)."""


class _Point(NamedTuple):
    """One evaluation of the Gauss-Newton search: where, in which cell, and what it gave."""

    g: np.ndarray
    cell: np.ndarray
    interp: Interpolation
    value: float
    gradient: np.ndarray
    model: WeightModel

    @property
    def setting_gradient(self):
        """d log-likelihood / d g, from this cell's side."""
        return self.interp.jacobian.T @ self.gradient


def _evaluate(objective, grid, g, cell):
    interp = grid.at_grid(g, cell)
    value, gradient, model = objective.with_model(interp)
    return _Point(np.asarray(g, dtype=float), cell, interp, value, gradient, model)


def raster_maximum(grid, model):
    """Grid coordinates of the largest value of a weight model on a raster of the grid."""
    points, weights = grid.raster(_RASTER_PER_CELL)
    values = weights @ model.linear - 0.5 * np.sum((weights @ model.quadratic) * weights, axis=1)
    return points[int(np.argmax(values))]


def _cell_step(point, correction, lower, upper):
    """Maximise the point's weight model over its cell box; returns (g, predicted gain).

    The model on the cell's corners, first-order corrected to the exact
    gradient (:func:`parametric_hmm.search.cell_model.cell_step`).
    """
    model, interp = point.model, point.interp
    return cell_step(
        model.linear, model.quadratic, interp.indices, interp.weights, point.gradient,
        correction, point.g, point.cell.astype(float), lower, upper,
    )  # fmt: skip


def _step_into(grid, point, neighbour, correction):
    """The maximum of the point's weight model in a neighbouring cell, or None.

    The exact gradient is known for the exemplars the two cells share (the
    face's corners); for the others the model's own gradient stands in.
    """
    interp = grid.at_grid(point.g, neighbour)
    model_gradient = point.model.linear - point.model.quadratic @ _dense(point)
    gradient = model_gradient[interp.indices]
    shared = np.isin(interp.indices, point.interp.indices)
    exact = dict(zip(point.interp.indices.tolist(), point.gradient, strict=True))
    gradient[shared] = [exact[i] for i in interp.indices[shared].tolist()]
    guess = _Point(point.g, neighbour, interp, point.value, gradient, point.model)
    lower, upper = grid.cell_box(neighbour)
    ahead, predicted = _cell_step(guess, correction, lower, upper)
    return ahead if predicted >= _MIN_GAIN else None


def _dense(point):
    """The point's blend weights over all exemplars."""
    weights = np.zeros(len(point.model.linear))
    weights[point.interp.indices] = point.interp.weights
    return weights


def _faces_to_cross(grid, point, lower, upper):
    """Neighbour cells across the faces at which the point's gradient points outward."""
    gradient = point.setting_gradient
    last = np.array(grid.shape) - 2
    neighbours = []
    for k in range(grid.n_dims):
        for side, at_face in ((-1, point.g[k] <= lower[k]), (1, point.g[k] >= upper[k])):
            inner = 0 <= point.cell[k] + side <= last[k]
            if at_face and inner and side * gradient[k] > 0:
                neighbour = point.cell.copy()
                neighbour[k] += side
                neighbours.append((k, side, neighbour))
    return neighbours


def _secant_update(correction, old, new, curvature_new):
    """BFGS update of the curvature correction from the step between two passes."""
    change = old.setting_gradient - new.setting_gradient  # minus the gradient's change
    return secant_update(correction, new.g - old.g, change, curvature_new)


def _gauss_newton_curvature(point):
    return gauss_newton_curvature(
        point.model.quadratic, point.interp.indices, point.interp.jacobian
    )


def gauss_newton_on_grid(objective, grid, g, max_iter=50):
    """The Gauss-Newton strategy from grid coordinates g; returns (g, log-likelihood, converged)."""
    point = _evaluate(objective, grid, g, grid.cell_of(g))
    correction = np.zeros((grid.n_dims, grid.n_dims))
    ridges = set()
    handed_over = False
    for _ in range(max_iter):
        lower, upper = grid.cell_box(point.cell)
        proposal, predicted = _cell_step(point, correction, lower, upper)
        if predicted < _MIN_GAIN or np.max(np.abs(proposal - point.g)) < 1e-9:
            crossed = False
            for k, side, neighbour in _faces_to_cross(grid, point, lower, upper):
                face = (k, side, tuple(point.cell), tuple(np.round(point.g, 9)))
                if face in ridges:
                    continue
                # First a step into the neighbour by this evaluation's model: an
                # improvement there settles it for one pass.
                ahead = _step_into(grid, point, neighbour, correction)
                if ahead is not None:
                    new = _evaluate(objective, grid, ahead, neighbour)
                    if new.value > point.value:
                        point, crossed = new, True
                        break
                beyond = _evaluate(objective, grid, point.g, neighbour)
                if side * beyond.setting_gradient[k] > 0:  # the value rises into the neighbour
                    point, crossed = beyond, True
                    break
                ridges.add(face)  # both sides fall away from the face: the maximum is on it
            if not crossed:
                return point.g, point.value, True
            continue
        new = _evaluate(objective, grid, proposal, point.cell)
        # Any two gradients give a secant, whether the step is kept or not.
        correction = _secant_update(correction, point, new, _gauss_newton_curvature(new))
        if new.value - point.value >= _TRUST * predicted:
            point = new
            continue
        best = new if new.value > point.value else point
        if handed_over:  # the model misjudges even after the quasi-Newton search
            return best.g, best.value, False
        handed_over = True
        g, value, on_face = _quasi_newton_in_cell(objective, grid, best, correction, lower, upper)
        if not on_face:
            return g, value, True
        point = _evaluate(objective, grid, g, best.cell)
    return point.g, point.value, False


def _quasi_newton_in_cell(objective, grid, point, correction, lower, upper):
    """Projected BFGS over the point's cell box, started with the Gauss-Newton curvature.

    Returns (g, log-likelihood, whether g lies on an inner face of the cell).
    """
    try:
        inverse = np.linalg.inv(_gauss_newton_curvature(point) + correction)
        np.linalg.cholesky(inverse)
    except np.linalg.LinAlgError:
        inverse = None
    g, value, _, _ = box_search(
        lambda x: objective.at(grid.at_grid(x, point.cell)),
        point.g,
        lower,
        upper,
        inverse_hessian=inverse,
        initial=(-point.value, -point.setting_gradient),
        min_gain=None if inverse is None else _MIN_GAIN,
    )
    outer_lower, outer_upper = grid.grid_bounds
    inner_lower, inner_upper = lower > outer_lower, upper < outer_upper
    on_face = np.any(((g <= lower) & inner_lower) | ((g >= upper) & inner_upper))
    return g, value, bool(on_face)
