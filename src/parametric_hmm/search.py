"""Setting search: the maximiser of a log-likelihood over an exemplar layout.

The search knows nothing of HMMs. It works on an *objective*, a function of
an :class:`~parametric_hmm.grid.Interpolation` (the exemplars blended at a
setting, their weights and the weights' Jacobian) that returns the
log-likelihood there and its gradient with respect to the blend weights;
the chain rule through the layout's Jacobian gives the gradient in setting
(or grid) coordinates. :meth:`ParametricHMM.estimate` supplies the objective.

On a grid the search runs in grid coordinates (a box), first on the coarse
layout of the outermost corners, then on the cells around that estimate,
moving the box when the optimum lands on its inner edge (a cell-boundary
safeguard). Scattered and linear layouts start at the best-scoring
exemplar and search the extended bounding box of the settings.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .grid import Interpolation, RectilinearGrid

__all__ = ["Objective", "ParameterEstimate", "box_search", "estimate_setting"]

Objective = Callable[[Interpolation], tuple[float, np.ndarray]]
"""``objective(interp) -> (log_likelihood, d log_likelihood / d interp.weights)``."""


class ParameterEstimate(NamedTuple):
    """Result of :func:`estimate_setting` and :meth:`ParametricHMM.estimate`."""

    parameter: np.ndarray
    """(d,) the estimated setting."""
    log_likelihood: float
    """The maximised log-likelihood, ``log P(X | model_at(parameter))``."""
    n_evaluations: int
    """Objective evaluations (forward-backward passes) spent."""
    converged: bool


class _Counted:
    """The negative objective in layout coordinates, counting evaluations."""

    def __init__(self, objective):
        self.objective = objective
        self.n_evaluations = 0

    def at(self, interp):
        self.n_evaluations += 1
        value, gradient = self.objective(interp)
        return -value, -(interp.jacobian.T @ gradient)


def box_search(
    function, start, lower, upper, *, inverse_hessian=None, max_iter=100, gtol=0.5, xtol=1e-4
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
    the estimate is scaled to the curvature it observes.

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
    value, gradient = function(x)
    n = len(x)
    first_update = inverse_hessian is None
    if first_update:
        inverse_hessian = np.eye(n) * min(1.0, 0.25 / max(np.max(np.abs(gradient)), 1e-12))
    for _ in range(max_iter):
        held = ((x <= lower) & (gradient > 0)) | ((x >= upper) & (gradient < 0))
        free = ~held
        if np.max(np.abs(gradient[free]), initial=0.0) < gtol:
            return x, -value, True, inverse_hessian
        direction = np.zeros(n)
        direction[free] = -inverse_hessian[np.ix_(free, free)] @ gradient[free]
        if direction @ gradient >= 0:  # not a descent direction: restart from steepest descent
            inverse_hessian = np.eye(n) * min(1.0, 0.25 / np.max(np.abs(gradient[free])))
            direction = np.where(free, -inverse_hessian.diagonal() * gradient, 0.0)
        step = 1.0
        for _ in range(30):
            candidate = np.clip(x + step * direction, lower, upper)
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
    coarse=None,
    start=None,
    hierarchical: bool = True,
) -> ParameterEstimate:
    """The setting maximising ``objective`` over ``layout``.

    Parameters
    ----------
    objective : Objective
    layout : RectilinearGrid, ScatteredLayout or LinearLayout
    coarse : RectilinearGrid, optional
        For a grid: the outer-corner layout (``layout.corners()``), cached by the caller.
    start : array of shape (d,), optional
        Starting setting; skips the coarse stage.
    hierarchical : bool
        Grid layouts: search the outer-corner model first, then refine
        (the paper's procedure). Otherwise start at the best exemplar.

    Returns
    -------
    ParameterEstimate
    """
    counted = _Counted(objective)
    if start is not None:
        start = np.asarray(start, dtype=float)
    if isinstance(layout, RectilinearGrid):
        coarse = layout.corners() if coarse is None else coarse
        p, log_likelihood, converged = _estimate_on_grid(
            counted, layout, coarse, start, hierarchical
        )
    else:
        p, log_likelihood, converged = _estimate_scattered(counted, layout, start)
    return ParameterEstimate(p, log_likelihood, counted.n_evaluations, converged)
