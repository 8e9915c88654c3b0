"""Blending exemplar parameters: pure functions on stacked exemplar arrays.

The model at a setting blends the exemplar models with the layout's
weights (docs/design.md §1.3): means and covariances linearly, durations in the
log domain. Stacks hold one row per exemplar: means (E, N, D), covariances
(E, N, ...), duration distributions (E, N, max_duration).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "blend_covariances",
    "blend_duration_probs",
    "blend_means",
    "floor_duration_probs",
    "weighted_sum",
]


def weighted_sum(weights, stack):
    """sum_c w_c stack[c] for a stack of arrays (one matrix product, no tensordot overhead)."""
    return (weights @ stack.reshape(len(stack), -1)).reshape(stack.shape[1:])


def blend_means(means, indices, weights):
    """sum_c w_c mu^c, array of shape (n_states, n_dims); means is (E, n_states, n_dims)."""
    return weighted_sum(weights, means[indices])


def blend_covariances(covars, indices, weights, covariance_type, floor):
    """sum_c w_c Sigma^c, kept positive definite when weights are negative.

    Inside a cell (all weights >= 0) the blend of positive definite matrices
    is positive definite. When extrapolating, a negative weight can make a
    state's blend indefinite; only then are that state's eigenvalues raised
    to ``floor`` (the model's covariance floor), the smallest change in the
    Frobenius norm that restores definiteness.
    """
    blended = weighted_sum(weights, covars[indices])
    if np.all(weights >= 0):
        return blended
    if covariance_type != "full":
        return np.maximum(blended, floor)
    try:
        np.linalg.cholesky(blended)
        return blended
    except np.linalg.LinAlgError:
        pass
    for i, matrix in enumerate(blended):
        values, vectors = np.linalg.eigh(matrix)
        if values[0] <= floor:
            blended[i] = (vectors * np.maximum(values, floor)) @ vectors.T
    return blended


def blend_duration_probs(duration_probs, indices, weights):
    """Duration distributions blended in the log domain and renormalised.

    ``log P(d) = sum_c w_c log P^c(d) + const`` is a proper distribution for
    any weights, negative ones included, and equals an exemplar's own
    distribution at its setting. Durations impossible for any blended
    exemplar stay impossible.
    """
    chosen = duration_probs[indices]  # (m, n_states, max_duration)
    possible = np.all(chosen > 0, axis=0)
    if not np.all(possible.any(axis=1)):
        raise ValueError("the blended exemplars share no possible state duration.")
    logs = np.log(np.where(possible, chosen, 1.0))
    blended = np.where(possible, weighted_sum(weights, logs), -np.inf)
    blended -= blended.max(axis=1, keepdims=True)
    probs = np.exp(blended)
    return probs / probs.sum(axis=1, keepdims=True)


def floor_duration_probs(duration_probs, floor, min_duration, max_duration):
    """Give every duration inside the bounds at least ``floor`` (renormalised).

    Exemplars recorded with very regular timing learn near-degenerate
    duration distributions (probabilities of 1e-50 or exact zeros from
    underflow are common); blending them in the log domain would then make
    timings between the exemplars' impossible. The floor keeps every
    duration in ``[min_duration, max_duration]`` possible.

    Parameters
    ----------
    duration_probs : array of shape (n_states, max_duration)
    floor : float
    min_duration, max_duration : int arrays of shape (n_states,)
    """
    durations = np.arange(1, duration_probs.shape[-1] + 1)
    allowed = (durations >= min_duration[:, None]) & (durations <= max_duration[:, None])
    floored = np.where(allowed, np.maximum(duration_probs, floor), 0.0)
    return floored / floored.sum(axis=-1, keepdims=True)
