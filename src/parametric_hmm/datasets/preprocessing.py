"""Preprocessing of movement sequences: time normalisation, centring, trimming rest.

Pure functions on (n_frames, n_dims) arrays of stacked point coordinates.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.interpolate import CubicSpline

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
    if _reuse_operator(len(X), n):
        out = _spline_operator(len(X), n) @ X
    else:
        out = CubicSpline(np.linspace(0.0, 1.0, len(X)), X, axis=0)(np.linspace(0.0, 1.0, n))
    out[[0, -1]] = X[[0, -1]]  # exactly, not up to the spline's rounding
    return out


_MAX_OPERATOR_SIZE = 250_000
"""Largest cached spline operator (n_in * n_out entries, 2 MB); longer sequences are
interpolated directly."""

_seen_lengths: dict[tuple[int, int], None] = {}


def _reuse_operator(n_in, n_out):
    """Whether to resample by the cached operator: a small one for lengths seen before.

    The spline is linear in the data, so resampling is one product with the
    spline of the identity (:func:`_spline_operator`); recognition resamples
    recordings of a few lengths to the models' length again and again, and
    then this costs microseconds instead of a spline set-up. A length seen
    for the first time (e.g. a stream's growing prefix) is interpolated
    directly, since building its operator costs more than one spline.
    """
    if n_in * n_out > _MAX_OPERATOR_SIZE:
        return False
    key = (n_in, n_out)
    if key in _seen_lengths:
        return True
    if len(_seen_lengths) >= 256:
        _seen_lengths.clear()
    _seen_lengths[key] = None
    return False


@functools.lru_cache(maxsize=32)
def _spline_operator(n_in, n_out):
    """The not-a-knot cubic spline from n_in to n_out evenly spaced frames, as a matrix."""
    source, target = np.linspace(0.0, 1.0, n_in), np.linspace(0.0, 1.0, n_out)
    operator = CubicSpline(source, np.eye(n_in), axis=0)(target)
    operator.setflags(write=False)
    return operator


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
