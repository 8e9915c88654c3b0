"""Duration bounds and duration distributions of the left-right HMM's states.

State i lasts between ``min_duration[i]`` and ``max_duration[i]`` frames;
its duration distribution is row i of an array of shape
(n_states, longest duration), ``probs[i, d-1]`` the probability of d frames.
"""

from __future__ import annotations

import numpy as np

from .._core import gaussian
from .._validation import check_count

__all__ = [
    "check_duration_probs",
    "check_hyperparameters",
    "duration_bounds",
    "fit_to_bounds",
    "raise_infeasible",
    "support_bounds",
    "uniform_duration_probs",
]


def duration_bounds(value, n_states, name):
    """``value`` (a scalar or one per state) as an int array of shape (n_states,), checked.

    Raises
    ------
    ValueError
        If the shape is neither () nor (n_states,) or a bound is not an integer >= 1.
    """
    bounds = (
        np.broadcast_to(np.asarray(value), (n_states,))
        if np.ndim(value) == 0
        else np.asarray(value)
    )
    if bounds.shape != (n_states,):
        raise ValueError(
            f"{name} must be a scalar or have shape ({n_states},), got {bounds.shape}."
        )
    if not np.all(bounds == np.round(bounds)) or np.any(bounds < 1):
        raise ValueError(f"{name} must hold integers >= 1, got {bounds.tolist()}.")
    return bounds.astype(np.int64)


def check_duration_probs(duration_probs, n_states):
    """Duration distributions as a float array of shape (n_states, n_durations), checked.

    The rows must be finite, non-negative and sum to one within 1e-8; they
    are returned as given (a model restored from a file keeps its exact values).
    """
    probs = np.array(duration_probs, dtype=float)
    if probs.ndim != 2 or probs.shape[0] != n_states:
        raise ValueError(
            f"duration_probs must have shape (n_states={n_states}, max_duration), "
            f"got {probs.shape}."
        )
    if not np.all(np.isfinite(probs)) or np.any(probs < 0):
        raise ValueError("duration_probs must be finite and non-negative.")
    sums = probs.sum(axis=1)
    if not np.allclose(sums, 1.0, rtol=0, atol=1e-8):
        raise ValueError(
            f"duration_probs rows must sum to 1 (got row sums of {np.round(sums, 6).tolist()})."
        )
    return probs


def support_bounds(probs):
    """(shortest, longest) duration of positive probability per state, int arrays (n_states,)."""
    support = probs > 0
    low = support.argmax(axis=1) + 1
    high = probs.shape[1] - support[:, ::-1].argmax(axis=1)
    return low.astype(np.int64), high.astype(np.int64)


def uniform_duration_probs(low, high):
    """Uniform distributions over ``[low[i], high[i]]``, array of shape (n_states, max(high)).

    A duration with zero initial probability stays impossible in every later
    EM iteration, so training starts from the whole allowed range.
    """
    durations = np.arange(1, high.max() + 1)
    support = (durations >= low[:, None]) & (durations <= high[:, None])
    return support / support.sum(axis=1, keepdims=True)


def check_hyperparameters(model):
    """Validate a LeftRightHMM's hyperparameters; returns its (min_duration, max_duration).

    Returns
    -------
    low, high : int arrays of shape (n_states,)
    """
    check_count(model.n_states, "n_states")
    check_count(model.n_iter, "n_iter")
    if not model.tol >= 0:
        raise ValueError(f"tol must be >= 0, got {model.tol!r}.")
    low = duration_bounds(model.min_duration, model.n_states, "min_duration")
    high = duration_bounds(model.max_duration, model.n_states, "max_duration")
    if np.any(low > high):
        raise ValueError(
            f"min_duration must not exceed max_duration (got {low.tolist()} > {high.tolist()})."
        )
    gaussian.check_covariance_type(model.covariance_type)
    if not model.min_covar >= 0:
        raise ValueError(f"min_covar must be >= 0, got {model.min_covar!r}.")
    return low, high


def fit_to_bounds(probs, low, high):
    """``probs`` with a column for every duration up to ``max(high)`` (zeros added), checked.

    Raises
    ------
    ValueError
        If a positive ``probs[i, d-1]`` lies outside ``[low[i], high[i]]``.
    """
    shortest, longest = support_bounds(probs)
    if np.any((shortest < low) | (longest > high)):
        raise ValueError(
            f"duration_probs with support {shortest.tolist()}..{longest.tolist()} do not "
            f"fit min_duration={low.tolist()} and max_duration={high.tolist()}."
        )
    missing = max(0, int(high.max()) - probs.shape[1])
    return np.pad(probs, ((0, 0), (0, missing))) if missing else probs


def raise_infeasible(model, X, name="X", *, complete=True):
    """Raise the ValueError that says why X has probability zero under the model.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    name : str
        How the message names X.
    complete : bool
        Whether X was scored as a whole movement or as the start of one.
    """
    low, high = model.length_range
    if not complete:
        low = 1
    if low <= len(X) <= high:
        raise ValueError(
            f"{name} has probability zero under the model although its length {len(X)} is "
            f"feasible ({low}..{high}); an emission density underflowed: check units."
        )
    if not complete:
        raise ValueError(
            f"{name} has {len(X)} frames, more than the longest movement of the model "
            f"({high} frames), so it cannot be the start of one."
        )
    raise ValueError(
        f"{name} has {len(X)} frames but the model accepts {low} to {high} frames "
        f"({model.n_states} states x {model.min_duration}..{model.max_duration} frames); "
        f"time-normalise it first, e.g. ph.resample(X, {(low + high) // 2})."
    )


def check_parameters(means, duration_probs, hyperparameters):
    """Means and duration probabilities of :meth:`LeftRightHMM.from_parameters`, checked.

    Sets ``n_states`` and, where not given, the duration bounds in
    ``hyperparameters`` (a dict, changed in place) from the support of the
    probabilities.

    Returns
    -------
    means : array of shape (n_states, n_dims)
    probs : array of shape (n_states, n_durations)
    """
    means = np.array(means, dtype=float)
    if means.ndim != 2:
        raise ValueError(f"means must have shape (n_states, n_dims), got {means.shape}.")
    n_states = means.shape[0]
    if not np.all(np.isfinite(means)):
        raise ValueError("means contain NaN or infinite values.")
    given = hyperparameters.setdefault("n_states", n_states)
    if given != n_states:
        raise ValueError(f"n_states={given!r} but means has {n_states} states.")
    probs = check_duration_probs(duration_probs, n_states)
    low, high = support_bounds(probs)
    hyperparameters.setdefault("min_duration", low)
    hyperparameters.setdefault("max_duration", high)
    return means, probs
