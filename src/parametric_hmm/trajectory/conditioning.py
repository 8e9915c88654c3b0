"""Conditioning the trajectory distribution on start, goal and via points; marginals, samples.

:func:`constraints` turns a start, a goal and via points into fixed
coordinates of frames; :func:`condition` conditions a
:class:`~.distribution.TrajectoryGaussian` on them.

**Conditioning** on ``c[f_k, j_k] = x_k`` is plain Gaussian conditioning,
``m + C_{:,c} C_cc^{-1} (x - m_c)`` and ``C - C_{:,c} C_cc^{-1} C_{c,:}``
(Cholesky of ``C_cc``, no inverse); through ``S_t S_s`` a constrained hand
moves the correlated elbow too. The mean needs only ``C_cc`` and one
D-vector per constrained frame; ``C_{:,c}`` is built for the marginal
standard deviations (:func:`marginal_std`) and the samples (:func:`sample`)
only. Samples of the conditioned Gaussian are unconditioned samples
corrected by the same gain (Matheron's rule).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular

from .._core.blas import serial_blas
from .distribution import temporal_correlation

__all__ = ["ConditionedTrajectory", "condition", "constraints", "marginal_std", "sample"]


class ConditionedTrajectory(NamedTuple):
    """A :class:`TrajectoryGaussian` conditioned on some coordinates of some frames.

    Parameters
    ----------
    mean : ndarray of shape (n_frames, n_dims)
        Conditional mean; constrained entries hold their values exactly.
    frames : ndarray of shape (n_constraints,)
        Frame of each constrained coordinate.
    dims : ndarray of shape (n_constraints,)
        Coordinate of each.
    factor : tuple or None
        ``cho_factor`` of ``C_cc``, or None without constraints.
    """

    mean: np.ndarray
    """(n_frames, n_dims) conditional mean; constrained entries hold their values exactly."""
    frames: np.ndarray
    """(n_constraints,) frame of each constrained coordinate."""
    dims: np.ndarray
    """(n_constraints,) coordinate of each."""
    factor: tuple
    """``cho_factor`` of ``C_cc``, or None without constraints."""


@serial_blas
def condition(gaussian, frames, dims, values):
    """Condition on ``c[frames[k], dims[k]] = values[k]`` (exactly).

    Only the constrained block ``C_cc`` is formed; the mean's correction
    ``C_{:,c} C_cc^{-1} r`` is applied as ``S_t sum_f R_tf (S_f g_f)``, one
    D-vector per constrained frame, instead of building the
    (n_frames x n_dims x n_constraints) cross-covariance, which only
    :func:`marginal_std` and :func:`sample` need.

    Parameters
    ----------
    gaussian : TrajectoryGaussian
    frames, dims : int arrays of shape (n_constraints,)
        Distinct (frame, coordinate) pairs.
    values : array of shape (n_constraints,)

    Returns
    -------
    ConditionedTrajectory

    Raises
    ------
    ValueError
        If the constrained coordinates are (numerically) linearly dependent
        under the model, e.g. two nearly identical rigid-body coordinates.
    """
    mean = gaussian.mean.copy()
    frames = np.asarray(frames, dtype=np.intp)
    dims = np.asarray(dims, dtype=np.intp)
    values = np.asarray(values, dtype=float)
    if len(frames) == 0:
        return ConditionedTrajectory(mean, frames, dims, None)
    unique, which = np.unique(frames, return_inverse=True)
    correlation = temporal_correlation(gaussian, unique)  # (T, n_unique)
    # C[(f_k, j_k), (f_l, j_l)] = R[f_k, f_l] (S_{f_k} S_{f_l})[j_k, j_l]; S_f symmetric,
    # so its column j_k is its row j_k.
    rows = gaussian.scales[frames, dims, :]  # (n_c, D)
    constrained = (rows @ rows.T) * correlation[frames][:, which]
    # A pivot that loses all but 1e-10 of its variance to the earlier
    # constraints means a (numerically) determined coordinate: its gain would
    # be noise. Refuse rather than amplify it.
    try:
        factor = cho_factor(0.5 * (constrained + constrained.T), lower=True, check_finite=False)
        pivots = np.diagonal(factor[0]) ** 2 / np.diagonal(constrained)
    except np.linalg.LinAlgError:
        pivots = np.zeros(1)
    if not np.all(pivots > 1e-10):
        raise ValueError(
            "the constraints are linearly dependent under the model (coordinates the "
            "model holds rigidly together, or frames too close for its smoothness): "
            "drop some of them."
        )
    gain = cho_solve(factor, values - mean[frames, dims], check_finite=False)
    pushed = np.zeros((len(unique), rows.shape[1]))
    np.add.at(pushed, which, rows * gain[:, None])  # S_f g_f per constrained frame
    mean += np.einsum("tij,tj->ti", gaussian.scales, correlation @ pushed)
    mean[frames, dims] = values
    return ConditionedTrajectory(mean, frames, dims, factor)


def _cross_covariance(gaussian, frames, dims):
    """``C_{:,c}``, shape (n_frames, n_dims, n_constraints): ``R[t, f_k] S_t S_{f_k}[:, j_k]``."""
    unique, which = np.unique(frames, return_inverse=True)
    correlation = temporal_correlation(gaussian, unique)[:, which]
    n_frames, n_dims = gaussian.mean.shape
    rows = gaussian.scales[frames, dims, :]
    product = np.reshape(gaussian.scales, (n_frames * n_dims, n_dims)) @ rows.T
    return product.reshape(n_frames, n_dims, -1) * correlation[:, None, :]


@serial_blas
def marginal_std(gaussian, conditioned):
    """Conditional marginal standard deviations; 0 where fixed.

    Parameters
    ----------
    gaussian : TrajectoryGaussian
        The unconditioned distribution.
    conditioned : ConditionedTrajectory
        Its conditioning, from :func:`condition`.

    Returns
    -------
    ndarray of shape (n_frames, n_dims)
    """
    variance = np.einsum("tij,tij->ti", gaussian.scales, gaussian.scales)  # diag(S_t S_t)
    if conditioned.factor is not None:
        cross = _cross_covariance(gaussian, conditioned.frames, conditioned.dims)
        n_frames, n_dims, n_c = cross.shape
        chol = np.tril(conditioned.factor[0])
        whitened = solve_triangular(chol, cross.reshape(-1, n_c).T, lower=True, check_finite=False)
        variance = variance - np.einsum("kn,kn->n", whitened, whitened).reshape(n_frames, n_dims)
        variance[conditioned.frames, conditioned.dims] = 0.0
    return np.sqrt(np.maximum(variance, 0.0))


@serial_blas
def sample(gaussian, conditioned, n_samples, rng):
    """Draws of the conditioned Gaussian.

    Unconditioned draws ``m + S z``, ``z = diag(s) Q^T (sqrt(g) eps)`` per whitened
    coordinate, corrected by Matheron's rule
    ``c + C_{:,c} C_cc^{-1} (x - c_c)``.

    Parameters
    ----------
    gaussian : TrajectoryGaussian
        The unconditioned distribution.
    conditioned : ConditionedTrajectory
        Its conditioning, from :func:`condition`.
    n_samples : int
        How many trajectories to draw.
    rng : numpy.random.Generator
        The source of randomness.

    Returns
    -------
    ndarray of shape (n_samples, n_frames, n_dims)
    """
    from scipy.fft import idct  # here, not at import: only synthesis needs it

    n_frames, n_dims = gaussian.mean.shape
    noise = rng.standard_normal((n_frames, n_dims * n_samples))
    temporal = idct(np.sqrt(gaussian.spectrum)[:, None] * noise, norm="ortho", axis=0)
    temporal = (gaussian.temporal_scale[:, None] * temporal).reshape(n_frames, n_dims, n_samples)
    draws = np.moveaxis(gaussian.scales @ temporal, 2, 0) + gaussian.mean
    if conditioned.factor is None:
        return draws
    frames, dims = conditioned.frames, conditioned.dims
    residual = conditioned.mean[frames, dims] - draws[:, frames, dims]  # (n, n_c)
    gain = cho_solve(conditioned.factor, residual.T)  # (n_c, n)
    draws += np.moveaxis(_cross_covariance(gaussian, frames, dims) @ gain, 2, 0)
    # The correction makes the draws equal the mean there; remove the rounding.
    draws[:, frames, dims] = conditioned.mean[frames, dims]
    return draws


# --------------------------------------------------------------------------
# Constraints from start, goal and via points
# --------------------------------------------------------------------------


def constraints(n_frames, n_dims, *, start=None, goal=None, via=None):
    """Frames, coordinates and values fixed by a start, a goal and via points.

    Parameters
    ----------
    n_frames, n_dims : int
    start, goal : array of shape (n_dims,), optional
        Values of the first / last frame; NaN where a coordinate is free.
    via : list of (fraction, array of shape (n_dims,)), optional
        ``fraction`` in [0, 1] of the duration: the frame nearest
        ``fraction * (n_frames - 1)``.

    Returns
    -------
    frames, dims : int arrays of shape (n_constraints,)
    values : array of shape (n_constraints,)

    Raises
    ------
    ValueError
        For a wrong shape, infinite values, a point with every coordinate
        NaN, a fraction outside [0, 1], or two different values for the same
        coordinate of the same frame.
    """
    points = []
    if start is not None:
        points.append(("start", 0, start))
    if goal is not None:
        points.append(("goal", n_frames - 1, goal))
    if via is not None:
        if isinstance(via, np.ndarray) or not all(
            isinstance(item, (tuple, list)) and len(item) == 2 for item in via
        ):
            raise TypeError("via must be a list of (fraction, point) pairs.")
        for k, (fraction, point) in enumerate(via):
            fraction = float(fraction)
            if not 0.0 <= fraction <= 1.0:
                raise ValueError(
                    f"via[{k}] has fraction {fraction!r}: a via point's fraction of the "
                    "duration must lie in [0, 1]."
                )
            points.append((f"via[{k}]", round(fraction * (n_frames - 1)), point))
    names, frames, dims, values, owners = [], [], [], [], []
    for name, frame, point in points:
        point = np.asarray(point, dtype=float)
        if point.shape != (n_dims,):
            raise ValueError(
                f"{name} must have shape ({n_dims},), one value per coordinate (NaN where "
                f"free), got {point.shape}."
            )
        if np.any(np.isinf(point)):
            raise ValueError(f"{name} contains infinite values; use NaN for free coordinates.")
        fixed = np.flatnonzero(~np.isnan(point))
        if len(fixed) == 0:
            raise ValueError(f"{name} is NaN everywhere and constrains nothing: leave it out.")
        owners.append(np.full(len(fixed), len(names)))
        names.append(name)
        frames.append(np.full(len(fixed), frame, dtype=np.intp))
        dims.append(fixed)
        values.append(point[fixed])
    if not names:
        return np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros(0)
    frames, dims, values, owners = map(np.concatenate, (frames, dims, values, owners))
    order = np.lexsort((owners, dims, frames))  # by frame, coordinate, then point
    frames, dims, values, owners = frames[order], dims[order], values[order], owners[order]
    repeated = (np.diff(frames) == 0) & (np.diff(dims) == 0)
    clashes = np.flatnonzero(repeated & (np.diff(values) != 0))
    if len(clashes):
        k = clashes[0]
        raise ValueError(
            f"{names[owners[k]]} and {names[owners[k + 1]]} both fix coordinate {dims[k]} of "
            f"frame {frames[k]}, to {float(values[k])!r} and {float(values[k + 1])!r}: move "
            "one of them or free it (NaN)."
        )
    keep = np.concatenate([[True], ~repeated])
    frames, dims, values = frames[keep], dims[keep], values[keep]
    return frames, dims, values
