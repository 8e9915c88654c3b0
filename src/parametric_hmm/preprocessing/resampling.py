"""Preprocessing of movement sequences: time normalisation, centring, trimming rest.

Pure functions on (n_frames, n_dims) arrays of stacked point coordinates.
"""

from __future__ import annotations

import numpy as np

from .._core.jit import compile_kernel

__all__ = ["center_on", "resample", "trim_rest"]


def _check(X, name="X"):
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"{name} must have shape (n_frames, n_dims), got {X.shape}.")
    if len(X) < 2:
        raise ValueError(f"{name} needs at least 2 frames to be resampled, got {len(X)}.")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} contains NaN or infinite values; fill gaps before resampling.")
    return X


def resample(X, n):
    """Time-normalise a sequence to ``n`` frames by a cubic spline.

    The first and last frames are kept; the frames in between are the
    not-a-knot cubic spline through the original frames, evaluated at ``n``
    evenly spaced times.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    n : int, at least 2

    Returns
    -------
    array of shape (n, n_dims)
    """
    X = _check(X)
    if int(n) != n or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}.")
    n = int(n)
    if len(X) == n:
        return X.copy()
    if len(X) < 4:  # too few frames for a cubic: piecewise linear
        source = np.linspace(0.0, 1.0, len(X))
        target = np.linspace(0.0, 1.0, n)
        return np.column_stack([np.interp(target, source, X[:, k]) for k in range(X.shape[1])])
    out = _not_a_knot_spline(X, n)
    out[[0, -1]] = X[[0, -1]]  # exactly, not up to the spline's rounding
    return out


@compile_kernel
def _not_a_knot_spline(Y, n):
    """The not-a-knot cubic spline through Y at evenly spaced knots, at n evenly spaced times.

    Written for uniform knots instead of calling scipy's general CubicSpline,
    whose set-up cost per call is large against the work: recognition time-normalises every
    movement (and a stream its growing prefix at every provisional estimate).
    In Hermite form with knot slopes m (knot spacing h, secants d_i), second
    derivatives are continuous where ``m_{i-1} + 4 m_i + m_{i+1} = 3 (d_{i-1} + d_i)``
    and the third derivative is continuous at the second and the
    second-to-last knot (not-a-knot), ``m_0 - m_2 = 2 (d_0 - d_1)``; eliminating
    ``m_2`` (``m_{n-3}``) with the first (last) interior equation keeps the
    system tridiagonal: ``m_0 + 2 m_1 = (5 d_0 + d_1) / 2`` and its mirror image.
    It is solved by elimination without pivoting, safe here: after the first
    row every pivot is at least 2 (interior rows 1, 4, 1), and the last one
    1 - 2 / (pivot before) > 0.4.

    Parameters
    ----------
    Y : array of shape (n_knots, n_dims), n_knots >= 4
    n : int

    Returns
    -------
    array of shape (n, n_dims)
    """
    n_knots, n_dims = Y.shape
    h = 1.0 / (n_knots - 1)
    slopes = np.empty((n_knots, n_dims))
    pivots = np.empty(n_knots)
    upper = np.empty(n_knots)  # super-diagonal after elimination
    for d in range(n_dims):
        first = (Y[1, d] - Y[0, d]) / h
        second = (Y[2, d] - Y[1, d]) / h
        slopes[0, d] = 0.5 * (5.0 * first + second)
        for i in range(1, n_knots - 1):
            slopes[i, d] = 3.0 * (Y[i + 1, d] - Y[i - 1, d]) / h
        before = (Y[n_knots - 2, d] - Y[n_knots - 3, d]) / h
        last = (Y[n_knots - 1, d] - Y[n_knots - 2, d]) / h
        slopes[n_knots - 1, d] = 0.5 * (before + 5.0 * last)
    # Forward elimination (the same matrix for every coordinate).
    pivots[0], upper[0] = 1.0, 2.0
    for i in range(1, n_knots):
        lower = 2.0 if i == n_knots - 1 else 1.0
        diagonal = 1.0 if i == n_knots - 1 else 4.0
        factor = lower / pivots[i - 1]
        pivots[i] = diagonal - factor * upper[i - 1]
        upper[i] = 1.0
        for d in range(n_dims):
            slopes[i, d] -= factor * slopes[i - 1, d]
    for d in range(n_dims):
        slopes[n_knots - 1, d] /= pivots[n_knots - 1]
        for i in range(n_knots - 2, -1, -1):
            slopes[i, d] = (slopes[i, d] - upper[i] * slopes[i + 1, d]) / pivots[i]
    out = np.empty((n, n_dims))
    for j in range(n):
        time = j / (n - 1) / h
        k = min(int(time), n_knots - 2)
        t = time - k
        t2 = t * t
        t3 = t2 * t
        a, b = 2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + t) * h
        c, e = -2 * t3 + 3 * t2, (t3 - t2) * h
        for d in range(n_dims):
            out[j, d] = a * Y[k, d] + b * slopes[k, d] + c * Y[k + 1, d] + e * slopes[k + 1, d]
    return out


def center_on(X, point_names, point="sternum"):
    """Express every point relative to one body point, frame by frame.

    Parameters
    ----------
    X : array of shape (n_frames, 3 * n_points)
    point_names : sequence of str, one per point (columns ``3k:3k+3``)
    point : str

    Returns
    -------
    array of shape (n_frames, 3 * n_points); the chosen point becomes zero.
    """
    X = np.asarray(X, dtype=float)
    names = list(point_names)
    if X.shape[1] != 3 * len(names):
        raise ValueError(
            f"X has {X.shape[1]} columns, expected 3 per point for {len(names)} points."
        )
    if point not in names:
        raise ValueError(f"point {point!r} is not among the point names {names}.")
    k = names.index(point)
    origin = X[:, 3 * k : 3 * k + 3]
    return X - np.tile(origin, len(names))


def trim_rest(X, threshold=0.02):
    """Drop the rest frames at both ends of a movement.

    A leading (trailing) frame is rest while every coordinate is within
    ``threshold`` (data units) of the first (last) frame; one rest frame is
    kept at each end so the movement still starts and ends at rest.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
        The movement.
    threshold : float, default 0.02
        Largest deviation from the end frame that still counts as rest, data units.

    Returns
    -------
    array of shape (n_kept, n_dims)
    """
    X = _check(X)
    moved_from_start = np.max(np.abs(X - X[0]), axis=1) > threshold
    moved_from_end = np.max(np.abs(X - X[-1]), axis=1) > threshold
    if not moved_from_start.any():
        raise ValueError(f"the sequence never moves more than threshold={threshold} from rest.")
    first = max(int(np.argmax(moved_from_start)) - 1, 0)
    last = min(len(X) - int(np.argmax(moved_from_end[::-1])), len(X) - 1)
    return X[first : last + 1].copy()
