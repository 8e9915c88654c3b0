"""Setting search: the maximiser of a log-likelihood over an exemplar layout.

The search knows nothing of HMMs. It works on an *objective*, a function of
an :class:`~parametric_hmm.layouts.grid.Interpolation` (the exemplars blended at a
setting, their weights and the weights' Jacobian) that returns the
log-likelihood there and its gradient with respect to the blend weights and,
on request, a :class:`WeightModel`: a quadratic model of the log-likelihood
in the weights of *all* exemplars (for an HMM, the Gauss-Newton model of one
posterior pass). The chain rule through the layout's Jacobian gives the
gradient in setting (or grid) coordinates.
:meth:`ParametricHMM.estimate` supplies the objective.

Three strategies (``search=``):

``"gauss-newton"`` (grids; the default)
    Start at the maximum of an initial weight model on a raster of the
    whole grid (the caller's alignment-free model), then take Gauss-Newton
    steps: each evaluation's weight model, first-order corrected to the
    exact gradient and with a secant (BFGS) correction of its curvature,
    is maximised over the current cell. The blend is only continuous
    across a cell face (its gradient jumps there), so a cell is left only
    through a face whose one-sided gradients both point across it; a face
    where they meet is a ridge and the maximum lies on it. A step the model
    misjudges (less than three quarters of its predicted gain) hands over to the
    projected BFGS search in the cell.
``"hierarchical"`` (grids)
    The paper's procedure: BFGS on the coarse layout of the outermost
    corners, then on the cells around that estimate, moving the box when the
    optimum lands on its inner edge.
``"best-exemplar"``
    BFGS from the exemplar whose own model scores highest, over the
    cells around it (grids) or the extended bounding box of the settings
    (scattered and linear layouts, which always use this strategy).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .._validation import check_count
from ..layouts.base import Interpolation
from ..layouts.grid import RectilinearGrid
from .cell_model import cell_step, gauss_newton_curvature, secant_update

__all__ = [
    "SEARCHES",
    "Objective",
    "ParameterEstimate",
    "WeightModel",
    "box_search",
    "estimate_setting",
]

SEARCHES = ("gauss-newton", "hierarchical", "best-exemplar")


class WeightModel(NamedTuple):
    """A quadratic model ``linear . v - 0.5 v^T quadratic v`` (plus a constant) of the
    log-likelihood in the weights v of all exemplars."""

    linear: np.ndarray
    """(n_exemplars,)"""
    quadratic: np.ndarray
    """(n_exemplars, n_exemplars), symmetric positive semi-definite."""


Objective = Callable[..., tuple]
"""``objective(interp) -> (log_likelihood, d log_likelihood / d interp.weights)``;
``objective(interp, with_model=True)`` adds the :class:`WeightModel` of that evaluation."""


class ParameterEstimate(NamedTuple):
    """Result of :func:`estimate_setting` and :meth:`ParametricHMM.estimate`."""

    parameter: np.ndarray
    """(d,) the estimated setting."""
    log_likelihood: float
    """The maximised log-likelihood, ``log P(X | model_at(parameter))``."""
    n_evaluations: int
    """Objective evaluations (forward-backward passes) spent."""
    converged: bool
    next_setting: np.ndarray | None = None
    """(d,) where the search would have evaluated next when its budget ran out,
    else ``None``: the ``start`` of a call that continues it."""


class _BudgetSpent(Exception):
    """The search used every evaluation it was allowed."""


class _Counted:
    """The objective, counting evaluations, keeping the best one, within an optional budget."""

    def __init__(self, objective, budget=None):
        self.objective = objective
        self.budget = budget
        self.n_evaluations = 0
        self.best = None  # (log-likelihood, setting) of the best evaluation so far
        self.pending = None  # the setting refused for want of budget

    def _call(self, interp, **options):
        if self.budget is not None and self.n_evaluations >= self.budget:
            self.pending = interp.setting
            raise _BudgetSpent
        self.n_evaluations += 1
        outcome = self.objective(interp, **options)
        if self.best is None or outcome[0] > self.best[0]:
            self.best = (outcome[0], interp.setting)
        return outcome

    def at(self, interp):
        """The negative objective and its gradient in layout coordinates (for box_search)."""
        value, gradient = self._call(interp)
        return -value, -(interp.jacobian.T @ gradient)

    def with_model(self, interp):
        """``(log_likelihood, weight gradient, WeightModel)`` at interp."""
        return self._call(interp, with_model=True)


def box_search(
    function,
    start,
    lower,
    upper,
    *,
    inverse_hessian=None,
    initial=None,
    max_iter=100,
    gtol=0.5,
    xtol=1e-4,
    min_gain=None,
):
    """Minimise ``function`` (returning value and gradient) over a box.

    A projected BFGS method: coordinates at a bound whose gradient points
    outward are held, the others take a quasi-Newton step, and a
    backtracking (Armijo) search along the projected path keeps every
    iterate inside the box. The settings have at most three dimensions, so
    this small dense method costs microseconds per step; scipy's L-BFGS-B
    spends milliseconds per call in its threaded BLAS set-up on a busy
    2-core machine, more than the likelihood evaluations themselves.

    ``gtol`` is in nats per unit of x, ``xtol`` in units of x (grid cells
    or setting units): the log-likelihood of a 100-frame movement curves by
    thousands of nats per cell, so both stop far below a millimetre.

    ``inverse_hessian`` is a starting curvature estimate (e.g. from a coarser
    stage); without one the first step is a short steepest-descent step and
    the estimate is scaled to the curvature it observes. ``initial`` is
    ``function(start)`` when the caller has it already (start inside the box).
    With ``min_gain`` (in units of the function) the search also stops, before
    evaluating it, at a quasi-Newton step that predicts less decrease than
    that, once the curvature estimate is informed (given, or updated once).

    Returns
    -------
    x : array of shape (d,)
    value : float
        Maximised log-likelihood (minus the minimised value).
    converged : bool
    inverse_hessian : array of shape (d, d)
        The final curvature estimate, to warm-start a refinement.
    """
    x = np.clip(np.asarray(start, dtype=float), lower, upper)
    value, gradient = function(x) if initial is None else initial
    n = len(x)
    first_update = inverse_hessian is None
    if first_update:
        inverse_hessian = np.eye(n) * min(1.0, 0.25 / max(np.max(np.abs(gradient)), 1e-12))
    for _ in range(max_iter):
        held = ((x <= lower) & (gradient > 0)) | ((x >= upper) & (gradient < 0))
        free = ~held
        if np.max(np.abs(gradient[free]), initial=0.0) < gtol:
            return x, -value, True, inverse_hessian
        if free.all():
            direction = -(inverse_hessian @ gradient)
        else:
            direction = np.zeros(n)
            direction[free] = -inverse_hessian[np.ix_(free, free)] @ gradient[free]
        predicted = -0.5 * (direction @ gradient)  # the quasi-Newton model's decrease
        if min_gain is not None and not first_update and 0 < predicted < min_gain:
            return x, -value, True, inverse_hessian
        if direction @ gradient >= 0:  # not a descent direction: restart from steepest descent
            inverse_hessian = np.eye(n) * min(1.0, 0.25 / np.max(np.abs(gradient[free])))
            direction = np.where(free, -inverse_hessian.diagonal() * gradient, 0.0)
        step = 1.0
        for _ in range(30):
            candidate = np.minimum(np.maximum(x + step * direction, lower), upper)
            new_value, new_gradient = function(candidate)
            if new_value <= value + 1e-4 * gradient @ (candidate - x):
                break
            step *= 0.5
        else:
            return x, -value, False, inverse_hessian
        s = candidate - x
        y = new_gradient - gradient
        x, value, gradient = candidate, new_value, new_gradient
        if np.max(np.abs(s)) < xtol:
            return x, -value, True, inverse_hessian
        curvature = s @ y
        if curvature > 1e-12 * np.linalg.norm(s) * np.linalg.norm(y):
            if first_update:  # scale the initial guess to the observed curvature
                inverse_hessian = np.eye(n) * (curvature / (y @ y))
                first_update = False
            rho = 1.0 / curvature
            left = np.eye(n) - rho * np.outer(s, y)
            inverse_hessian = left @ inverse_hessian @ left.T + rho * np.outer(s, s)
    return x, -value, False, inverse_hessian


_RASTER_PER_CELL = 8
"""Start raster of the Gauss-Newton search: points per cell and axis."""
_MIN_GAIN = 1e-4
"""Stop when the model predicts less gain than this (nats)."""
_TRUST = 0.75
"""A step realising less than this fraction of its predicted gain is misjudged (the
trust-region convention for a very successful step; on the simulator's test movements
0.75 took 6.2 passes for a poorly fitting type against 6.8 at 0.5, the own type
unchanged)."""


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


def _raster_maximum(grid, model):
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


def _gauss_newton_on_grid(objective, grid, g, max_iter=50):
    """The Gauss-Newton strategy from grid coordinates g (see the module docstring)."""
    point = _evaluate(objective, grid, g, grid._cell(g))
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


def _estimate_on_grid(objective, grid, coarse, start, hierarchical):
    lower, upper = grid.grid_bounds
    converged = True
    curvature = None
    if start is not None:
        g = grid.to_grid(start, clip=True)
    elif hierarchical:
        coarse_lower, coarse_upper = coarse.grid_bounds
        g_coarse, _, converged, coarse_curvature = box_search(
            lambda g: objective.at(coarse.at_grid(g)),
            np.full(grid.n_dims, 0.5),
            coarse_lower,
            coarse_upper,
            xtol=1e-2,  # it only picks the cells to refine in
        )
        g = grid.to_grid(coarse.to_setting(g_coarse), clip=True)
        # One coarse cell spans (n_k - 1) fine cells along axis k: carry the
        # curvature over so the refinement starts with Newton-like steps.
        scale = np.diag(np.array(grid.shape, dtype=float) - 1)
        curvature = scale @ coarse_curvature @ scale
    else:
        g = _best_node(objective, grid)
    # Refine on the cells around the estimate; if the optimum sits on an inner
    # edge of that box, the maximum may lie in the next cells: move and repeat.
    for _ in range(grid.n_dims * max(grid.shape)):
        cell = np.floor(np.clip(g, 0, np.array(grid.shape) - 1 - 1e-9))
        box_lower = np.maximum(lower, cell - 1)
        box_upper = np.minimum(upper, cell + 2)
        g, log_likelihood, converged, curvature = box_search(
            lambda x: objective.at(grid.at_grid(x)),
            g,
            box_lower,
            box_upper,
            inverse_hessian=curvature,
        )
        on_inner_edge = ((g <= box_lower + 1e-7) & (box_lower > lower)) | (
            (g >= box_upper - 1e-7) & (box_upper < upper)
        )
        if not np.any(on_inner_edge):
            break
    return grid.to_setting(g), log_likelihood, converged


def _best_node(objective, grid):
    """Grid coordinates of the exemplar whose own model scores X highest."""
    nodes = list(np.ndindex(*grid.shape))
    values = [-objective.at(grid.at_grid(np.array(node, dtype=float)))[0] for node in nodes]
    return np.array(nodes[int(np.argmax(values))], dtype=float)


def _estimate_scattered(objective, layout, start):
    settings = layout.settings
    if start is None:
        values = []
        for e in range(len(settings)):
            interp = layout.interpolate(settings[e], clip=True)
            values.append(-objective.at(interp)[0])
        start = settings[int(np.argmax(values))]
    extent = np.ptp(settings, axis=0)
    lower = settings.min(axis=0) - layout.extrapolation * extent
    upper = settings.max(axis=0) + layout.extrapolation * extent
    p, log_likelihood, converged, _ = box_search(
        lambda x: objective.at(layout.interpolate(x, clip=True)), start, lower, upper
    )
    return layout.interpolate(p, clip=True).setting, log_likelihood, converged


def estimate_setting(
    objective: Objective,
    layout,
    *,
    search: str = "gauss-newton",
    coarse=None,
    start=None,
    initial_model: WeightModel | None = None,
    max_evaluations: int | None = None,
) -> ParameterEstimate:
    """The setting maximising ``objective`` over ``layout``.

    Parameters
    ----------
    objective : Objective
    layout : RectilinearGrid, ScatteredLayout or LinearLayout
    search : {"gauss-newton", "hierarchical", "best-exemplar"}
        The strategy (module docstring); layouts other than grids always
        search from the best exemplar.
    coarse : RectilinearGrid, optional
        For ``"hierarchical"``: the outer-corner layout (``layout.corners()``),
        cached by the caller.
    start : array of shape (d,), optional
        Starting setting; skips the start stage of every strategy.
    initial_model : WeightModel, optional
        For ``"gauss-newton"``: where on the grid to start (its raster
        maximum); without it the search starts at the grid's centre.
    max_evaluations : int, optional
        Stop after this many evaluations with the best setting evaluated
        (``converged=False``) and the one the search would have evaluated
        next (``next_setting``). Started there, the next call continues the
        search: a provisional estimate of a growing prefix spends one pass
        per call this way.

    Returns
    -------
    ParameterEstimate
    """
    if search not in SEARCHES:
        raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}.")
    if max_evaluations is not None:
        max_evaluations = check_count(max_evaluations, "max_evaluations")
    counted = _Counted(objective, max_evaluations)
    if start is not None:
        start = np.asarray(start, dtype=float)
    try:
        outcome = _search(counted, layout, search, coarse, start, initial_model)
        p, log_likelihood, converged = outcome
    except _BudgetSpent:
        log_likelihood, p = counted.best
        converged = False
    return ParameterEstimate(p, log_likelihood, counted.n_evaluations, converged, counted.pending)


def _search(counted, layout, search, coarse, start, initial_model):
    if not isinstance(layout, RectilinearGrid):
        return _estimate_scattered(counted, layout, start)
    if search == "gauss-newton":
        if start is not None:
            g = layout.to_grid(start, clip=True)
        elif initial_model is not None:
            g = _raster_maximum(layout, initial_model)
        else:
            g = (np.array(layout.shape, dtype=float) - 1) / 2
        g, log_likelihood, converged = _gauss_newton_on_grid(counted, layout, g)
        return layout.to_setting(g), log_likelihood, converged
    coarse = layout.corners() if coarse is None else coarse
    return _estimate_on_grid(counted, layout, coarse, start, search == "hierarchical")
