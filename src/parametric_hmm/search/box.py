"""Projected BFGS over a box (:func:`box_search`) and the setting searches built on it.

The ``"hierarchical"`` and ``"best-exemplar"`` strategies of
:func:`~.setting_search.estimate_setting` on a grid
(:func:`estimate_in_boxes`), and the search over a scattered or linear
layout (:func:`estimate_scattered`), each maximise the objective with
:func:`box_search` over boxes of the layout.
"""

from __future__ import annotations

import numpy as np

__all__ = ["box_search", "estimate_in_boxes", "estimate_scattered"]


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


def estimate_in_boxes(objective, grid, coarse, start, hierarchical):
    """The ``"hierarchical"`` or ``"best-exemplar"`` search on a grid.

    Parameters
    ----------
    objective : the counted objective of :func:`~.setting_search.estimate_setting`
        Its ``at(interp)`` gives the negative log-likelihood and its gradient.
    grid, coarse : RectilinearGrid
        The layout and its outer-corner layout (used with ``hierarchical``).
    start : array of shape (d,) or None
        Starting setting; None starts on ``coarse`` (``hierarchical``) or at
        the best exemplar.
    hierarchical : bool

    Returns
    -------
    setting : array of shape (d,)
    log_likelihood : float
    converged : bool
    """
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


def estimate_scattered(objective, layout, start):
    """The search over a scattered or linear layout, from ``start`` or the best exemplar.

    The box is the settings' bounding box extended by ``layout.extrapolation``
    of its extent on each side. Arguments and results as for
    :func:`estimate_in_boxes`.
    """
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
