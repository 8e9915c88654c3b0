"""Gaussian state densities: covariance checks, regularisation and log-densities.

Three covariance types are supported, with the shapes of hmmlearn/scikit-learn:

``"full"``      covars of shape (n_states, n_dims, n_dims)
``"diag"``      covars of shape (n_states, n_dims)
``"spherical"`` covars of shape (n_states,)

Densities are evaluated through the *whitening* factor ``W_i = L_i^{-1}``
of the Cholesky factor ``Sigma_i = L_i L_i^T`` (obtained by a triangular
solve, never by inverting Sigma), so that
``log N(x | mu_i, Sigma_i) = -0.5 * (D log 2 pi + |W_i (x - mu_i)|^2) - log det L_i``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import BACKEND, compile_kernel

__all__ = [
    "COVARIANCE_TYPES",
    "GaussianFactors",
    "add_variance",
    "as_full",
    "check_covariances",
    "factorize",
    "log_densities",
    "log_density_gradients",
    "weighted_covariances",
    "weighted_means",
    "whitened_moments",
]

COVARIANCE_TYPES = ("full", "diag", "spherical")
LOG_2PI = np.log(2.0 * np.pi)


class GaussianFactors(NamedTuple):
    """Per-state factors for fast log-density evaluation."""

    means: np.ndarray
    """(n_states, n_dims)"""
    whitening: np.ndarray
    """(n_states, n_dims, n_dims) lower-triangular ``L^{-1}`` (full), or
    (n_states, n_dims) inverse standard deviations (diag, spherical)."""
    log_normalizer: np.ndarray
    """(n_states,) ``-0.5 D log 2 pi - log det L``."""


def check_covariance_type(covariance_type):
    if covariance_type not in COVARIANCE_TYPES:
        raise ValueError(
            f"covariance_type must be one of {COVARIANCE_TYPES}, got {covariance_type!r}."
        )


def check_covariances(covars, covariance_type, n_states, n_dims):
    """Validate shape and positive definiteness; return a float64 copy."""
    check_covariance_type(covariance_type)
    covars = np.array(covars, dtype=float)
    expected = {
        "full": (n_states, n_dims, n_dims),
        "diag": (n_states, n_dims),
        "spherical": (n_states,),
    }[covariance_type]
    if covars.shape != expected:
        raise ValueError(
            f"{covariance_type!r} covars must have shape {expected}, got {covars.shape}."
        )
    if not np.all(np.isfinite(covars)):
        raise ValueError("covars contain NaN or infinite values.")
    if covariance_type == "full":
        if not np.allclose(covars, np.swapaxes(covars, 1, 2), rtol=1e-10, atol=0.0):
            raise ValueError("full covars must be symmetric matrices.")
        factorize(np.zeros((n_states, n_dims)), covars, "full")
    elif np.any(covars <= 0):
        bad = np.flatnonzero((covars <= 0).reshape(n_states, -1).any(axis=1))
        raise ValueError(
            f"{covariance_type!r} covars must be positive; states {bad.tolist()} are not."
        )
    return covars


def add_variance(covars, variance):
    """Covariances with ``variance`` added to every variance (``variance * I`` for full ones)."""
    covars = np.asarray(covars, dtype=float)
    if covars.ndim == 3:
        return covars + variance * np.eye(covars.shape[-1])
    return covars + variance


def as_full(covars, covariance_type, n_dims):
    """Expand any covariance type to full matrices of shape (n_states, n_dims, n_dims)."""
    covars = np.asarray(covars, dtype=float)
    if covariance_type == "full":
        return covars
    if covariance_type == "diag":
        return covars[:, :, None] * np.eye(n_dims)
    return covars[:, None, None] * np.eye(n_dims)


def factorize(means, covars, covariance_type):
    """Whitening factors and normalisers of every state density.

    Raises
    ------
    ValueError
        If a full covariance is not positive definite (names the states and
        suggests a larger ``min_covar``).
    """
    means = np.asarray(means, dtype=float)
    n_states, n_dims = means.shape
    if covariance_type == "full":
        if BACKEND == "numba":
            whitening, log_det, ok = _whitening_loops(np.ascontiguousarray(covars))
            if ok:
                log_normalizer = -0.5 * n_dims * LOG_2PI - log_det
                return GaussianFactors(np.ascontiguousarray(means), whitening, log_normalizer)
        try:
            cholesky = np.linalg.cholesky(covars)
        except np.linalg.LinAlgError:
            bad = [i for i in range(n_states) if not _is_positive_definite(covars[i])]
            raise ValueError(
                f"covariance of states {bad} is not positive definite; the data may be "
                "degenerate (constant or collinear coordinates): increase min_covar."
            ) from None
        whitening = _invert_lower(cholesky)
        log_det = np.log(np.diagonal(cholesky, axis1=1, axis2=2)).sum(axis=1)
    else:
        variances = covars if covariance_type == "diag" else np.repeat(covars[:, None], n_dims, 1)
        whitening = 1.0 / np.sqrt(variances)
        log_det = 0.5 * np.log(variances).sum(axis=1)
    log_normalizer = -0.5 * n_dims * LOG_2PI - log_det
    return GaussianFactors(
        np.ascontiguousarray(means), np.ascontiguousarray(whitening), log_normalizer
    )


@compile_kernel
def _whitening_loops(covars):
    """Cholesky factor L of every covariance, then W = L^{-1} and log det L, in one pass.

    Returns ``ok=False`` (and garbage) if a matrix is not positive definite,
    so the caller can fall back to LAPACK and name the offending states.
    The states are innermost: each state gets the usual row-by-row
    Cholesky and forward substitution, but the loops run across the states
    (one SIMD lane each) instead of state after state through short
    dependent loops; the setting search factorises a blend of 20 states of
    21 x 21 at every pass.
    """
    n_states, n_dims, _ = covars.shape
    stacked = np.empty((n_dims, n_dims, n_states))  # (row, column, state)
    for i in range(n_states):
        for r in range(n_dims):
            for c in range(r + 1):
                stacked[r, c, i] = covars[i, r, c]
    L = np.zeros((n_dims, n_dims, n_states))
    total = np.empty(n_states)
    for r in range(n_dims):
        for c in range(r + 1):
            total[:] = stacked[r, c]
            for k in range(c):
                for i in range(n_states):
                    total[i] -= L[r, k, i] * L[c, k, i]
            if r == c:
                for i in range(n_states):
                    if not total[i] > 0.0:
                        return np.zeros_like(covars), np.zeros(n_states), False
                    L[r, r, i] = np.sqrt(total[i])
            else:
                for i in range(n_states):
                    L[r, c, i] = total[i] / L[c, c, i]
    inverse = np.zeros((n_dims, n_dims, n_states))
    for c in range(n_dims):
        for i in range(n_states):
            inverse[c, c, i] = 1.0 / L[c, c, i]
        for r in range(c + 1, n_dims):
            total[:] = 0.0
            for k in range(c, r):
                for i in range(n_states):
                    total[i] += L[r, k, i] * inverse[k, c, i]
            for i in range(n_states):
                inverse[r, c, i] = -total[i] / L[r, r, i]
    whitening = np.zeros_like(covars)
    log_det = np.zeros(n_states)
    for i in range(n_states):
        for r in range(n_dims):
            log_det[i] += np.log(L[r, r, i])
            for c in range(r + 1):
                whitening[i, r, c] = inverse[r, c, i]
    return whitening, log_det, True


def _invert_lower(cholesky):
    """L^{-1} of a stack of lower-triangular factors, by a solve (NumPy path)."""
    identity = np.broadcast_to(np.eye(cholesky.shape[-1]), cholesky.shape)
    # solve leaves rounding above the diagonal: keep the factor exactly triangular.
    return np.tril(np.linalg.solve(cholesky, identity))


def _is_positive_definite(matrix):
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True


def log_densities(X, factors, frames=None):
    """``log N(x_t | mu_i, Sigma_i)`` for every frame and state.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    factors : GaussianFactors
    frames : (first, last) int arrays of shape (n_states,), optional
        Compute state i only on frames first[i]..last[i] and give ``-inf``
        elsewhere (frames a chain cannot occupy,
        :func:`parametric_hmm._core.kernels.occupied_frames`).

    Returns
    -------
    array of shape (n_frames, n_states)
    """
    X = np.ascontiguousarray(X, dtype=float)
    n_states = factors.means.shape[0]
    if frames is None:
        first, last = np.zeros(n_states, np.int64), np.full(n_states, len(X) - 1, np.int64)
    else:
        first, last = (np.asarray(bound, dtype=np.int64) for bound in frames)
    if factors.whitening.ndim == 3:
        kernel = _full_loops if BACKEND == "numba" else _full_numpy
    else:
        kernel = _diag_loops if BACKEND == "numba" else _diag_numpy
    return kernel(X, factors.means, factors.whitening, factors.log_normalizer, first, last)


def _outside_windows(out, first, last):
    """Set ``out[t, i] = -inf`` outside first[i] <= t <= last[i] (the NumPy forms)."""
    t = np.arange(out.shape[0])[:, None]
    out[(t < first[None, :]) | (t > last[None, :])] = -np.inf
    return out


NEGLIGIBLE = 1e-12
"""Posterior weights at or below this are left out of the moment sums."""

# Only reassociation and contraction are allowed: the inputs are finite and the
# result must stay IEEE-exact for -inf/NaN semantics elsewhere.
_FAST = {"reassoc", "contract", "nsz", "arcp"}


_BLOCK = 128  # frames per block: keeps a block's residuals (n_dims x 128) in L1 cache


@compile_kernel(fastmath=_FAST)
def _full_loops(X, means, whitening, log_normalizer, first, last):
    # Loops run with time innermost over contiguous residual rows, so the
    # compiler vectorises them; the triangular structure halves the work;
    # each state's frames are processed in cache-sized blocks.
    n_frames, n_dims = X.shape
    n_states = means.shape[0]
    out = np.full((n_frames, n_states), -np.inf)
    residual = np.empty((n_dims, _BLOCK))
    projection = np.empty(_BLOCK)
    quadratic = np.empty(_BLOCK)
    for i in range(n_states):
        for begin in range(max(first[i], 0), min(last[i], n_frames - 1) + 1, _BLOCK):
            size = min(_BLOCK, min(last[i], n_frames - 1) + 1 - begin)
            for c in range(n_dims):
                mean = means[i, c]
                for t in range(size):
                    residual[c, t] = X[begin + t, c] - mean
            quadratic[:size] = 0.0
            for r in range(n_dims):
                projection[:size] = 0.0
                for c in range(r + 1):
                    weight = whitening[i, r, c]
                    for t in range(size):
                        projection[t] += weight * residual[c, t]
                for t in range(size):
                    quadratic[t] += projection[t] * projection[t]
            for t in range(size):
                out[begin + t, i] = log_normalizer[i] - 0.5 * quadratic[t]
    return out


def _full_numpy(X, means, whitening, log_normalizer, first, last):
    # (n_states, n_frames, n_dims) whitened residuals, one small product per state.
    residuals = X[None, :, :] - means[:, None, :]
    whitened = np.einsum("ird,itd->itr", whitening, residuals, optimize=False)
    out = (log_normalizer[:, None] - 0.5 * np.sum(whitened**2, axis=2)).T
    return _outside_windows(out, first, last)


@compile_kernel(fastmath=_FAST)
def _diag_loops(X, means, inverse_std, log_normalizer, first, last):
    n_frames, n_dims = X.shape
    n_states = means.shape[0]
    out = np.full((n_frames, n_states), -np.inf)
    quadratic = np.empty(n_frames)
    for i in range(n_states):
        begin, end = max(first[i], 0), min(last[i], n_frames - 1) + 1
        quadratic[:] = 0.0
        for k in range(n_dims):
            mean = means[i, k]
            scale = inverse_std[i, k]
            for t in range(begin, end):
                z = (X[t, k] - mean) * scale
                quadratic[t] += z * z
        for t in range(begin, end):
            out[t, i] = log_normalizer[i] - 0.5 * quadratic[t]
    return out


def _diag_numpy(X, means, inverse_std, log_normalizer, first, last):
    z = (X[:, None, :] - means[None, :, :]) * inverse_std[None, :, :]
    out = log_normalizer[None, :] - 0.5 * np.sum(z**2, axis=2)
    return _outside_windows(out, first, last)


DENSITY_IMPLEMENTATIONS = {
    "loops": {"full": _full_loops, "diag": _diag_loops},
    "numpy": {"full": _full_numpy, "diag": _diag_numpy},
}
"""Both forms of the density kernels, for parity tests."""


def whitened_moments(X, weights, factors):
    """Posterior-weighted moments of the whitened residuals ``z = W_i (x_t - mu_i)``.

    The sufficient statistics of the exact likelihood gradient (Fisher's
    identity) with respect to the state means and covariances.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    weights : array of shape (n_frames, n_states)
    factors : GaussianFactors

    Returns
    -------
    first : array of shape (n_states, n_dims)
        ``sum_t w_ti z_ti``.
    second : array of shape (n_states, n_dims, n_dims) (full) or (n_states, n_dims)
        ``sum_t w_ti z_ti z_ti^T`` (full), or its diagonal.
    """
    X = np.ascontiguousarray(X, dtype=float)
    weights = np.ascontiguousarray(weights)
    if factors.whitening.ndim == 3:
        kernel = _full_moments_loops if BACKEND == "numba" else _full_moments_numpy
    else:
        kernel = _diag_moments_numpy
    return kernel(X, weights, factors.means, factors.whitening)


@compile_kernel(fastmath=_FAST)
def _compact_residuals(X, weights, means, i, active, residual):
    """Gather the frames where state i's weight exceeds NEGLIGIBLE and their residuals.

    Fills ``active[:n]`` with the frame indices and ``residual[:, :n]``
    (n_dims x n, contiguous in time) with ``x_t - mu_i``; returns n.
    """
    n = 0
    for t in range(X.shape[0]):
        if weights[t, i] > NEGLIGIBLE:
            active[n] = t
            n += 1
    for c in range(X.shape[1]):
        for k in range(n):
            residual[c, k] = X[active[k], c] - means[i, c]
    return n


@compile_kernel(fastmath=_FAST)
def _full_moments_loops(X, weights, means, whitening):
    # Frames with negligible weight are skipped (compacted), as in _scatter_loops.
    n_frames, n_dims = X.shape
    n_states = means.shape[0]
    first = np.zeros((n_states, n_dims))
    second = np.zeros((n_states, n_dims, n_dims))
    residual = np.empty((n_dims, n_frames))
    z = np.empty((n_dims, n_frames))
    weighted = np.empty((n_dims, n_frames))
    active = np.empty(n_frames, dtype=np.int64)
    for i in range(n_states):
        n = _compact_residuals(X, weights, means, i, active, residual)
        for r in range(n_dims):
            z[r, :n] = 0.0
            for c in range(r + 1):
                coefficient = whitening[i, r, c]
                for k in range(n):
                    z[r, k] += coefficient * residual[c, k]
            total = 0.0
            for k in range(n):
                weighted[r, k] = weights[active[k], i] * z[r, k]
                total += weighted[r, k]
            first[i, r] = total
            for c in range(r + 1):
                total = 0.0
                for k in range(n):
                    total += weighted[r, k] * z[c, k]
                second[i, r, c] = total
                second[i, c, r] = total
    return first, second


def _full_moments_numpy(X, weights, means, whitening):
    z = (X[None, :, :] - means[:, None, :]) @ np.swapaxes(whitening, 1, 2)  # (N, T, D)
    weighted = z * weights.T[:, :, None]
    return weighted.sum(axis=1), np.swapaxes(weighted, 1, 2) @ z


def _diag_moments_numpy(X, weights, means, inverse_std):
    z = (X[None, :, :] - means[:, None, :]) * inverse_std[:, None, :]
    weighted = z * weights.T[:, :, None]
    return weighted.sum(axis=1), np.sum(weighted * z, axis=1)


def log_density_gradients(X, weights, factors, covariance_type):
    """Gradients of ``sum_ti w_ti log N(x_t | mu_i, Sigma_i)`` for the means and covariances.

    With whitened residuals ``z_ti = W_i (x_t - mu_i)``, ``Sigma_i^{-1} = W_i^T W_i``
    and mass ``n_i = sum_t w_ti``: ``W_i^T sum_t w_ti z_ti`` for the means and
    ``0.5 W_i^T (sum_t w_ti z_ti z_ti^T - n_i I) W_i`` for the covariances
    (its diagonal for ``"diag"``, its trace for ``"spherical"``).

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    weights : array of shape (n_frames, n_states)
    factors : GaussianFactors
    covariance_type : str

    Returns
    -------
    means : array of shape (n_states, n_dims)
    covars : array in the shape of the covariances of ``covariance_type``
        For ``"full"`` the symmetric gradient G, ``dl = sum(G * dSigma)``.
    """
    mass = np.asarray(weights).sum(axis=0)
    first, second = whitened_moments(X, weights, factors)
    whitening = factors.whitening
    if whitening.ndim == 3:
        n_dims = whitening.shape[1]
        second[:, np.arange(n_dims), np.arange(n_dims)] -= mass[:, None]
        d_means = np.einsum("ir,irs->is", first, whitening)
        return d_means, 0.5 * (np.swapaxes(whitening, 1, 2) @ second @ whitening)
    d_means = first * whitening
    diagonal = 0.5 * (second - mass[:, None]) * whitening**2
    if covariance_type == "spherical":
        return d_means, diagonal.sum(axis=1)
    return d_means, diagonal


MOMENT_IMPLEMENTATIONS = {"loops": _full_moments_loops, "numpy": _full_moments_numpy}
"""Both forms of the full-covariance moment kernel, for parity tests."""


# --------------------------------------------------------------------------
# M-step estimators
# --------------------------------------------------------------------------


def weighted_means(X, weights):
    """Posterior-weighted means ``sum_t w_ti x_t / sum_t w_ti``, array of shape (n_states, n_dims).

    Compiled over the frames with non-negligible weight, instead of a (20 x 9000) @
    (9000 x 21) product through a multi-threaded BLAS, whose thread wake-up costs
    many times the work when the other cores are busy.
    """
    X = np.ascontiguousarray(X, dtype=float)
    weights = np.ascontiguousarray(weights)
    mass = weights.sum(axis=0)
    if BACKEND == "numba":
        return _weighted_sums_loops(X, weights) / mass[:, None]
    return weights.T @ X / mass[:, None]


@compile_kernel(fastmath=_FAST)
def _weighted_sums_loops(X, weights):
    n_frames, n_dims = X.shape
    n_states = weights.shape[1]
    out = np.zeros((n_states, n_dims))
    for t in range(n_frames):
        for i in range(n_states):
            w = weights[t, i]
            if w > NEGLIGIBLE:
                for k in range(n_dims):
                    out[i, k] += w * X[t, k]
    return out


def weighted_covariances(X, weights, means, covariance_type, min_covar):
    """Posterior-weighted covariances with a floor, for the M-step.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    weights : array of shape (n_frames, n_states)
        State posteriors; every column must have positive mass.
    means : array of shape (n_states, n_dims)
    covariance_type : str
    min_covar : float
        Added to every variance (the diagonal): the covariance floor that
        keeps constant coordinates and tiny exemplars positive definite.

    Returns
    -------
    covars in the shape of ``covariance_type``.
    """
    n_dims = X.shape[1]
    mass = weights.sum(axis=0)
    if covariance_type == "full":
        kernel = _scatter_loops if BACKEND == "numba" else _scatter_numpy
        covars = kernel(np.ascontiguousarray(X), np.ascontiguousarray(weights), means)
        covars /= mass[:, None, None]
        covars += min_covar * np.eye(n_dims)
        return covars
    # E[(x - mu)^2] per dimension, computed around the mean (no cancellation).
    variances = (
        np.stack([weights[:, i] @ (X - means[i]) ** 2 for i in range(means.shape[0])])
        / mass[:, None]
    )
    if covariance_type == "diag":
        return variances + min_covar
    return variances.mean(axis=1) + min_covar


@compile_kernel(fastmath=_FAST)
def _scatter_loops(X, weights, means):
    """sum_t w_ti (x_t - mu_i)(x_t - mu_i)^T over the frames where w_ti > NEGLIGIBLE.

    A left-right chain gives each state posterior mass on a narrow band of
    frames only (about 6 % of the frames at the paper setting carry more
    than 1e-12), so those frames are first compacted per state. The terms
    dropped change a covariance by about 1e-12 times the mean squared
    residual of the far frames: for metre-scale data ~1e-11 m^2, far below
    the covariance floor ``min_covar``.
    """
    n_frames, n_dims = X.shape
    n_states = means.shape[0]
    out = np.empty((n_states, n_dims, n_dims))
    residual = np.empty((n_dims, n_frames))
    weighted = np.empty(n_frames)
    active = np.empty(n_frames, dtype=np.int64)
    for i in range(n_states):
        n = _compact_residuals(X, weights, means, i, active, residual)
        for r in range(n_dims):
            for k in range(n):
                weighted[k] = weights[active[k], i] * residual[r, k]
            for c in range(r + 1):
                total = 0.0
                for k in range(n):
                    total += weighted[k] * residual[c, k]
                out[i, r, c] = total
                out[i, c, r] = total
    return out


def _scatter_numpy(X, weights, means):
    residuals = X[None, :, :] - means[:, None, :]
    return np.einsum("ti,itr,itc->irc", weights, residuals, residuals, optimize=True)
