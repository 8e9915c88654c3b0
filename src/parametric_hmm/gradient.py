"""The log-likelihood of a left-right chain with its exact gradients, from one pass.

By Fisher's identity the gradient of a log-likelihood is the posterior
expectation of the gradient of the complete-data log density, so one
forward-backward pass gives it exactly (:class:`ScoreGradient`). Used by
:meth:`LeftRightHMM.score_gradient` and, without building a model object, by
the setting search (:func:`log_likelihood_gradient`, :func:`blended_gradient`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _fused, _kernels, gaussian
from ._jit import BACKEND

__all__ = ["ScoreGradient", "blended_gradient", "gradients", "log_likelihood_gradient"]


class ScoreGradient(NamedTuple):
    """Result of :meth:`LeftRightHMM.score_gradient`: a log-likelihood and its gradients."""

    log_likelihood: float
    means: np.ndarray
    """(n_states, n_dims): d l / d means_."""
    covars: np.ndarray
    """d l / d covars_, in the shape of ``covars_``; for full covariances the symmetric
    matrix G with ``dl = sum(G * dSigma)`` for every symmetric change dSigma."""
    log_durations: np.ndarray
    """(n_states, max_duration): d l / d eta for duration log-weights eta with
    ``duration_probs_ = softmax(eta)`` over each state's possible durations (zero elsewhere;
    rows sum to zero)."""


_ZERO_PROBABILITY = (
    "the sequence has probability zero under the model (an emission density underflowed "
    "or its length is impossible); check that its units match the training data."
)


def log_likelihood_gradient(
    X,
    means,
    covars,
    duration_probs,
    *,
    covariance_type: str = "full",
    complete: bool = True,
) -> ScoreGradient:
    """:meth:`LeftRightHMM.score_gradient` for given parameters, without building a model.

    The setting search evaluates dozens of blended models per movement; this
    skips the model object, its cache and the input checks.

    Parameters
    ----------
    X : float64 array of shape (n_frames, n_dims), already validated
    means, covars, duration_probs
        As the fitted attributes of a :class:`LeftRightHMM`.
    covariance_type : str
    complete : bool

    Raises
    ------
    ValueError
        If X has probability zero under the parameters.
    """
    factors = gaussian.factorize(means, covars, covariance_type)
    with np.errstate(divide="ignore"):
        log_durations = np.log(duration_probs)
    outcome = gradients(X, factors, log_durations, duration_probs, covariance_type, complete)
    if outcome is None:
        raise ValueError(_ZERO_PROBABILITY)
    return outcome


def gradients(X, factors, log_durations, probs, covariance_type, complete):
    """ScoreGradient from one forward-backward pass; None if X is impossible."""
    result = _kernels.forward_backward(
        gaussian.log_densities(X, factors), log_durations, complete=complete
    )
    if result.log_likelihood == -np.inf:
        return None
    d_means, d_covars = gaussian.log_density_gradients(
        X, result.state_posteriors, factors, covariance_type
    )
    d_eta = _duration_gradient(
        result.duration_posteriors, result.open_posteriors, log_durations, probs, complete
    )
    return ScoreGradient(result.log_likelihood, d_means, d_covars, d_eta)


def _duration_gradient(finished, unfinished, log_durations, probs, complete):
    """d l / d eta (duration log-weights) from the finished and unfinished visit posteriors."""
    d_log_probs = finished
    if not complete:
        survival = np.exp(_kernels.log_survival(log_durations))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(survival > 0, unfinished / survival, 0.0)
        d_log_probs = d_log_probs + probs * np.cumsum(ratio, axis=1)
    return d_log_probs - probs * d_log_probs.sum(axis=1, keepdims=True)


def blended_gradient(
    X,
    means_stack,
    covars_stack,
    log_probs_stack,
    support_stack,
    indices,
    weights,
    *,
    covariance_type: str,
    noise_variance: float = 0.0,
    complete: bool = True,
):
    """Log-likelihood of a blend of exemplar models and its gradient w.r.t. the blend weights.

    The compiled path of the setting search: the model has means
    ``sum_c w_c means_stack[indices[c]]``, covariances ``sum_c w_c
    covars_stack[indices[c]] + noise_variance I`` and duration distributions
    blended in the log domain (``log P = sum_c w_c log P^c`` renormalised, on
    the durations every blended exemplar allows); the gradient chains
    :meth:`~parametric_hmm.LeftRightHMM.score_gradient` through the blend. Returns None (use
    :func:`log_likelihood_gradient` on the blended parameters) without
    numba, for diagonal or spherical covariances, when a blended covariance
    is not positive definite, or when a state has no common duration.

    Parameters
    ----------
    X : float64 array of shape (n_frames, n_dims), already validated
    means_stack : C-contiguous array of shape (n_exemplars, n_states, n_dims)
    covars_stack : C-contiguous array of shape (n_exemplars, n_states, n_dims, n_dims)
    log_probs_stack : array of shape (n_exemplars, n_states, max_duration)
        Exemplar duration log-probabilities, 0 where impossible.
    support_stack : bool array of shape (n_exemplars, n_states, max_duration)
    indices : int array of shape (m,)
    weights : array of shape (m,)

    Returns
    -------
    log_likelihood : float
    weight_gradient : array of shape (m,)
    """
    if BACKEND != "numba" or covariance_type != "full":
        return None
    ok, log_likelihood, gradient = _fused.blended_gradient_full(
        X,
        means_stack,
        covars_stack,
        log_probs_stack,
        support_stack,
        np.asarray(indices, dtype=np.int64),
        np.asarray(weights, dtype=float),
        float(noise_variance),
        complete,
    )
    if not ok:
        return None
    if log_likelihood == -np.inf:
        raise ValueError(_ZERO_PROBABILITY)
    return float(log_likelihood), gradient
