"""The maximum of a quadratic weight model over one cell of a grid, compiled.

Inside a cell the blend weights are the multilinear corner weights ``v(u)``
of the cell coordinates u, so a weight model ``linear . v - 0.5 v^T Q v``
(:class:`parametric_hmm.search.setting_search.WeightModel` on the cell's corners) is a
polynomial in u. The Gauss-Newton search maximises one such model per
likelihood pass; these loops do it with no Python between the steps.
"""

from __future__ import annotations

import numpy as np

from .._core.jit import compile_kernel

__all__ = [
    "cell_step",
    "corner_terms",
    "gauss_newton_curvature",
    "maximise_in_cell",
    "secant_update",
]


@compile_kernel
def corner_terms(u, weights, jacobian, hessian):
    """Multilinear corner weights at cell coordinates u with their first and second
    derivatives (:func:`~parametric_hmm.layouts.grid.multilinear_weights`, corner c's bit k
    is the k-th most significant bit of c)."""
    n_dims = u.shape[0]
    for c in range(weights.shape[0]):
        factors = np.empty(n_dims)
        signs = np.empty(n_dims)
        for k in range(n_dims):
            upper = (c >> (n_dims - 1 - k)) & 1
            factors[k] = u[k] if upper else 1.0 - u[k]
            signs[k] = 1.0 if upper else -1.0
        weight = 1.0
        for k in range(n_dims):
            weight *= factors[k]
        weights[c] = weight
        for k in range(n_dims):
            product = signs[k]
            for j in range(n_dims):
                if j != k:
                    product *= factors[j]
            jacobian[c, k] = product
            for l in range(n_dims):
                if l == k:
                    hessian[c, k, l] = 0.0
                    continue
                product = signs[k] * signs[l]
                for j in range(n_dims):
                    if j != k and j != l:
                        product *= factors[j]
                hessian[c, k, l] = product


@compile_kernel
def _cell_value(linear, quadratic, weights):
    """``linear . v - 0.5 v^T quadratic v`` and the residual ``linear - quadratic v``."""
    m = weights.shape[0]
    residual = np.empty(m)
    value = 0.0
    for c in range(m):
        total = 0.0
        for e in range(m):
            total += quadratic[c, e] * weights[e]
        residual[c] = linear[c] - total
        value += weights[c] * (linear[c] - 0.5 * total)
    return value, residual


@compile_kernel
def _solve_positive(matrix, rhs, free):
    """Solve the free block of a small symmetric system by Cholesky; None-like (ok=False)
    if that block is not positive definite."""
    n = rhs.shape[0]
    index = np.empty(n, dtype=np.int64)
    k = 0
    for i in range(n):
        if free[i]:
            index[k] = i
            k += 1
    factor = np.zeros((k, k))
    for r in range(k):
        for c in range(r + 1):
            total = matrix[index[r], index[c]]
            for j in range(c):
                total -= factor[r, j] * factor[c, j]
            if r == c:
                if not total > 1e-12 * (1.0 + abs(matrix[index[r], index[r]])):
                    return False, np.zeros(n)
                factor[r, r] = np.sqrt(total)
            else:
                factor[r, c] = total / factor[c, c]
    y = np.empty(k)
    for r in range(k):
        total = rhs[index[r]]
        for j in range(r):
            total -= factor[r, j] * y[j]
        y[r] = total / factor[r, r]
    x = np.zeros(n)
    for r in range(k - 1, -1, -1):
        total = y[r]
        for j in range(r + 1, k):
            total -= factor[j, r] * x[index[j]]
        x[index[r]] = total / factor[r, r]
    return True, x


@compile_kernel
def maximise_in_cell(linear, quadratic, correction, u, lower, upper):
    """Maximise ``linear . v(u) - 0.5 v(u)^T quadratic v(u)`` over the box [lower, upper].

    ``v(u)`` are the cell's multilinear corner weights, so the model is a
    polynomial in u. Projected Newton steps use its exact Hessian plus the
    secant ``correction``, or the Gauss-Newton part ``J^T quadratic J +
    correction`` where the exact one is not negative definite, with
    backtracking until the model does not decrease. Compiled: the search
    calls it once per evaluation, dozens of small steps each.

    Returns
    -------
    u : array of shape (d,)
    gain : float
        Model increase from the start.
    """
    n_dims, m = u.shape[0], linear.shape[0]
    weights = np.empty(m)
    jacobian = np.empty((m, n_dims))
    hessian = np.empty((m, n_dims, n_dims))
    u = np.minimum(np.maximum(u, lower), upper)
    corner_terms(u, weights, jacobian, hessian)
    start, residual = _cell_value(linear, quadratic, weights)
    value = start
    gradient = np.empty(n_dims)
    curvature = np.empty((n_dims, n_dims))
    exact = np.empty((n_dims, n_dims))
    free = np.empty(n_dims, dtype=np.bool_)
    candidate = np.empty(n_dims)
    for _ in range(50):
        for k in range(n_dims):
            total = 0.0
            for c in range(m):
                total += jacobian[c, k] * residual[c]
            gradient[k] = total
            free[k] = not ((u[k] <= lower[k] and total < 0) or (u[k] >= upper[k] and total > 0))
        for k in range(n_dims):
            for l in range(n_dims):
                total = correction[k, l]
                second = 0.0
                for c in range(m):
                    row = 0.0
                    for e in range(m):
                        row += quadratic[c, e] * jacobian[e, l]
                    total += jacobian[c, k] * row
                    second += residual[c] * hessian[c, k, l]
                curvature[k, l] = total
                exact[k, l] = total - second
        if not free.any():
            break
        ok, step = _solve_positive(exact, gradient, free)
        if not ok:
            ok, step = _solve_positive(curvature, gradient, free)
            if not ok:
                break
        accepted = False
        for _ in range(40):
            for k in range(n_dims):
                candidate[k] = min(max(u[k] + step[k], lower[k]), upper[k])
            corner_terms(candidate, weights, jacobian, hessian)
            trial, trial_residual = _cell_value(linear, quadratic, weights)
            if trial >= value:
                accepted = True
                break
            step *= 0.5
        if not accepted:
            corner_terms(u, weights, jacobian, hessian)
            break
        moved = 0.0
        for k in range(n_dims):
            moved = max(moved, abs(candidate[k] - u[k]))
            u[k] = candidate[k]
        value, residual = trial, trial_residual
        if moved < 1e-10:
            break
    return u, value - start


@compile_kernel
def cell_step(linear, quadratic, indices, weights, gradient, correction, g, cell, lower, upper):
    """:func:`maximise_in_cell` for one pass's weight model on a cell's corners.

    ``linear`` and ``quadratic`` span all exemplars; ``indices``, ``weights``
    and ``gradient`` are the cell's corners, their blend weights and the exact
    log-likelihood gradient there. The model's linear term is shifted so its
    gradient at the blend equals the exact one. Returns the maximiser in
    grid coordinates and the model's predicted gain.
    """
    m = indices.shape[0]
    local_quadratic = np.empty((m, m))
    local_linear = np.empty(m)
    for a in range(m):
        modelled = linear[indices[a]]
        for b in range(m):
            local_quadratic[a, b] = quadratic[indices[a], indices[b]]
            modelled -= quadratic[indices[a], indices[b]] * weights[b]
        local_linear[a] = linear[indices[a]] + gradient[a] - modelled
    u, gain = maximise_in_cell(
        local_linear, local_quadratic, correction, g - cell, lower - cell, upper - cell
    )
    return cell + u, gain


@compile_kernel
def gauss_newton_curvature(quadratic, indices, jacobian):
    """``J^T Q J`` of a pass's weight model on a cell's corners, in grid coordinates."""
    m, n_dims = jacobian.shape
    out = np.zeros((n_dims, n_dims))
    for a in range(m):
        for b in range(m):
            q = quadratic[indices[a], indices[b]]
            for k in range(n_dims):
                for l in range(n_dims):
                    out[k, l] += jacobian[a, k] * q * jacobian[b, l]
    return out


@compile_kernel
def secant_update(correction, step, change, curvature):
    """BFGS update of the curvature correction from one step (Powell's skip rule).

    ``change`` is minus the change of the gradient along ``step``; the full
    curvature ``curvature + correction`` is updated and the correction
    returned. Pairs with too little curvature along the step are skipped.
    """
    n_dims = step.shape[0]
    full = curvature + correction
    product = full @ step
    along = step @ product
    secant = step @ change
    if along <= 0 or secant <= 0.2 * along:
        return correction.copy()
    updated = np.empty((n_dims, n_dims))
    for k in range(n_dims):
        for l in range(n_dims):
            updated[k, l] = (
                full[k, l] - product[k] * product[l] / along + change[k] * change[l] / secant
            )
    return updated - curvature
