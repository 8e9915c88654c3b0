"""Baum-Welch for :class:`~parametric_hmm.hmm.model.LeftRightHMM`: start, E-step, M-step.

The functions set the model's fitted attributes (``means_``, ``covars_``,
``duration_probs_``, ``log_likelihood_history_``, ``converged_``); the
model's :meth:`~parametric_hmm.hmm.model.LeftRightHMM.fit` and
:meth:`~parametric_hmm.hmm.model.LeftRightHMM.fit_from` call them.
"""

from __future__ import annotations

import itertools

import numpy as np

from .. import _validation
from .._core import gaussian, kernels
from ..execution.local import map_chunks
from .durations import raise_infeasible, uniform_duration_probs

__all__ = [
    "FIXABLE",
    "baum_welch",
    "check_fixed",
    "check_options",
    "check_sequences",
    "copy_start",
    "segment_start",
]

FIXABLE = ("means", "covars", "durations")
"""The parameters ``fixed`` may hold at their starting values."""


def check_fixed(fixed):
    """``fixed`` as a set, checked to name only :data:`FIXABLE` parameters."""
    if isinstance(fixed, str):
        raise TypeError(f"fixed must be an iterable of parameter names, got the string {fixed!r}.")
    fixed = set(fixed)
    unknown = fixed - set(FIXABLE)
    if unknown:
        raise ValueError(
            f"fixed may only name 'means', 'covars' and 'durations', got {sorted(unknown)}."
        )
    return fixed


def check_options(n_iter, shrinkage):
    """``n_iter``, checked with the ``shrinkage`` weight of :meth:`LeftRightHMM.fit_from`."""
    if not isinstance(n_iter, (int, np.integer)) or n_iter < 1:
        raise ValueError(f"n_iter must be a positive integer, got {n_iter!r}.")
    if shrinkage is not None and not 0 <= shrinkage[1] <= 1:
        raise ValueError(f"the shrinkage weight must lie in [0, 1], got {shrinkage[1]!r}.")
    return n_iter


def check_sequences(model, sequences, n_dims, low, high):
    """The training sequences, checked: frames of ``n_dims`` values, lengths within the bounds."""
    sequences = _validation.check_sequences(sequences, n_dims)
    shortest, longest = int(low.sum()), int(high.sum())
    for k, X in enumerate(sequences):
        if not shortest <= len(X) <= longest:
            raise ValueError(
                f"sequence {k} has {len(X)} frames but the model accepts {shortest} to "
                f"{longest} frames ({model.n_states} states x {model.min_duration}.."
                f"{model.max_duration} frames); time-normalise it first, e.g. "
                f"ph.resample(X, {(shortest + longest) // 2})."
            )
    return sequences


def segment_start(model, sequences, low, high):
    """Start parameters from a uniform segmentation: every sequence cut into n_states parts."""
    n_frames = sum(len(X) for X in sequences)
    weights = np.zeros((n_frames, model.n_states))
    row = 0
    for X in sequences:
        states = (np.arange(len(X)) * model.n_states) // len(X)
        weights[row + np.arange(len(X)), states] = 1.0
        row += len(X)
    X_all = np.concatenate(sequences)
    model.means_ = gaussian.weighted_means(X_all, weights)
    model.covars_ = gaussian.weighted_covariances(
        X_all, weights, model.means_, model.covariance_type, model.min_covar
    )
    model.duration_probs_ = uniform_duration_probs(low, high)


def copy_start(model, init, low, high):
    """Start parameters copied from the fitted model ``init`` (durations padded to max(high)).

    Raises
    ------
    ValueError
        If ``init`` has other states or durations outside this model's bounds.
    """
    init._check_fitted()
    if init.n_states != model.n_states or init.covariance_type != model.covariance_type:
        raise ValueError(
            f"init has {init.n_states} {init.covariance_type!r} states, this model "
            f"{model.n_states} {model.covariance_type!r} states."
        )
    probs = init.duration_probs_
    durations = np.arange(1, probs.shape[1] + 1)
    outside = (durations < low[:, None]) | (durations > high[:, None])
    if probs.shape[1] > high.max() or np.any(probs[outside] > 0):
        raise ValueError("init's duration distributions lie outside this model's duration bounds.")
    means, covars = init.means_.copy(), init.covars_.copy()
    padded = np.zeros((model.n_states, high.max()))
    padded[:, : probs.shape[1]] = probs
    model.means_, model.covars_, model.duration_probs_ = means, covars, padded


def baum_welch(model, sequences, *, fixed, n_iter, shrinkage, n_jobs):
    """EM iterations from the model's current parameters; returns whether they converged.

    Parameters
    ----------
    model : LeftRightHMM
        Holds the start parameters; updated in place.
    sequences : list of arrays of shape (n_frames_k, n_dims)
        Checked: feasible lengths, the model's frame dimension.
    fixed : set of str
        Parameters (of :data:`FIXABLE`) kept at their start values.
    n_iter : int
        Maximum number of iterations.
    shrinkage : (array, float) or None
        ``(target_covars, alpha)``: every M-step covariance becomes
        ``(1 - alpha) * Sigma + alpha * target``.
    n_jobs : int or None
        Threads for the E-step.
    """
    X_all = np.concatenate(sequences)
    offsets = np.cumsum([0] + [len(X) for X in sequences])
    history = []
    model.log_likelihood_history_ = history
    model.converged_ = False
    for _ in range(n_iter):
        posteriors, duration_counts, log_likelihood = _e_step(model, X_all, offsets, n_jobs)
        if history and (log_likelihood - history[-1]) < model.tol * len(X_all):
            history.append(log_likelihood)
            model.converged_ = True
            break
        history.append(log_likelihood)
        _m_step(model, X_all, posteriors, duration_counts, fixed)
        if shrinkage is not None and "covars" not in fixed:
            target, alpha = shrinkage
            model.covars_ = (1.0 - alpha) * model.covars_ + alpha * target
    return model.converged_


def _e_step(model, X_all, offsets, n_jobs):
    """(state posteriors (n_frames, n_states), duration counts, total log-likelihood)."""
    factors, log_durations = model._inference_args()
    # The sequences' emission and forward-backward passes are independent
    # kernel calls (n_jobs threads run them at once); the sums below run
    # in sequence order, so the result is the serial one exactly.
    bounds = list(itertools.pairwise(offsets))
    passes = map_chunks(
        _forward_backward_chunk, bounds, shared=(X_all, factors, log_durations), n_jobs=n_jobs
    )
    posteriors = np.empty((len(X_all), len(log_durations)))
    duration_counts = np.zeros_like(log_durations)
    total = 0.0
    for k, ((start, stop), result) in enumerate(zip(bounds, passes, strict=True)):
        if result.log_likelihood == -np.inf:
            raise_infeasible(model, X_all[start:stop], name=f"sequence {k}")
        posteriors[start:stop] = result.state_posteriors
        duration_counts += result.duration_posteriors
        total += result.log_likelihood
    return posteriors, duration_counts, total


def _m_step(model, X_all, posteriors, duration_counts, fixed):
    # Every state is visited at least min_duration frames per sequence, so
    # its posterior mass is positive and the divisions below are safe.
    means = model.means_ if "means" in fixed else gaussian.weighted_means(X_all, posteriors)
    if "covars" not in fixed:
        model.covars_ = gaussian.weighted_covariances(
            X_all, posteriors, means, model.covariance_type, model.min_covar
        )
    model.means_ = np.array(means)
    if "durations" not in fixed:
        model.duration_probs_ = duration_counts / duration_counts.sum(axis=1, keepdims=True)


def _forward_backward_chunk(shared, bounds):
    """Forward-backward results of the sequences X_all[start:stop], (start, stop) in bounds."""
    X_all, factors, log_durations = shared
    first = bounds[0][0]
    log_b = gaussian.log_densities(X_all[first : bounds[-1][1]], factors)
    return [
        kernels.forward_backward(log_b[start - first : stop - first], log_durations)
        for start, stop in bounds
    ]


def fit_from_segments(model, sequences, fixed, n_jobs):
    """Baum-Welch from every sequence cut into ``n_states`` equal parts (``LeftRightHMM.fit``)."""
    if check_fixed(fixed):
        raise ValueError("fixed parameters need a starting model: pass init=model.")
    low, high = model.duration_bounds()
    sequences = check_sequences(model, sequences, None, low, high)
    segment_start(model, sequences, low, high)
    baum_welch(model, sequences, fixed=set(), n_iter=model.n_iter, shrinkage=None, n_jobs=n_jobs)


def fit_from_model(model, sequences, init, fixed, n_iter, shrinkage, n_jobs):
    """Baum-Welch from the parameters of ``init`` (:meth:`LeftRightHMM.fit_from`)."""
    n_iter = check_options(n_iter, shrinkage)
    fixed = check_fixed(fixed)
    low, high = model.duration_bounds()
    init._check_fitted()
    sequences = check_sequences(model, sequences, init.n_dims, low, high)
    copy_start(model, init, low, high)
    baum_welch(model, sequences, fixed=fixed, n_iter=n_iter, shrinkage=shrinkage, n_jobs=n_jobs)
