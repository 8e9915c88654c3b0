"""The log-likelihood of a left-right chain with its exact gradients, from one pass.

By Fisher's identity the gradient of a log-likelihood is the posterior
expectation of the gradient of the complete-data log density, so one
forward-backward pass gives it exactly (:class:`ScoreGradient`). Used by
:meth:`LeftRightHMM.score_gradient` and, without building a model object, by
the setting search (:func:`log_likelihood_gradient`, :func:`blended_gradient`).

With state posteriors ``g_ti``, whitened residuals
``z_ti = W_i (x_t - mu_i)`` (``Sigma_i^{-1} = W_i^T W_i``) and
posterior mass ``n_i = sum_t g_ti``:

``dl/dmu_i = W_i^T sum_t g_ti z_ti``,
``dl/dSigma_i = 0.5 W_i^T (sum_t g_ti z_ti z_ti^T - n_i I) W_i``,
and for the duration log-weights ``dl/deta_i(d) = c_i(d) - P_i(d) sum_d' c_i(d')``
with ``c_i(d) = dl/dlog P_i(d)``: the expected number of finished
visits of length d, plus for an unfinished movement the survival
term ``P_i(d) sum_{e<=d} k_i(e) / S_i(e)`` of the visit still under
way (``k_i(e)``: probability that state i has lasted e frames at the
end; ``S_i(e)`` its survival probability).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._core import fused, gaussian, kernels
from .._core.jit import BACKEND

__all__ = [
    "ScoreGradient",
    "blended_gradient",
    "flat_projection",
    "gradients",
    "log_likelihood_gradient",
    "projected_means",
    "uniform_segmentation",
    "weight_model",
    "weight_model_linear",
    "weight_model_quadratic",
]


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
    means_stack=None,
):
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
    means_stack : array of shape (n_exemplars, n_states, n_dims), optional
        Exemplar means: also return the Gauss-Newton weight model of this
        pass over them (:func:`weight_model`).

    Returns
    -------
    ScoreGradient, or (ScoreGradient, (linear, quadratic)) with ``means_stack``

    Raises
    ------
    ValueError
        If X has probability zero under the parameters.
    """
    factors = gaussian.factorize(means, covars, covariance_type)
    with np.errstate(divide="ignore"):
        log_durations = np.log(duration_probs)
    outcome = _posterior_pass(X, factors, log_durations, duration_probs, covariance_type, complete)
    if outcome is None:
        raise ValueError(_ZERO_PROBABILITY)
    score_gradient, posteriors = outcome
    if means_stack is None:
        return score_gradient
    projected = projected_means(means_stack, factors.whitening)
    return score_gradient, weight_model(projected, factors.whitening, X, posteriors)


def gradients(X, factors, log_durations, probs, covariance_type, complete):
    """ScoreGradient from one forward-backward pass; None if X is impossible."""
    outcome = _posterior_pass(X, factors, log_durations, probs, covariance_type, complete)
    return None if outcome is None else outcome[0]


def _posterior_pass(X, factors, log_durations, probs, covariance_type, complete):
    """(ScoreGradient, state posteriors (n_frames, n_states)); None if X is impossible."""
    frames = kernels.occupied_frames(log_durations, len(X), complete)
    result = kernels.forward_backward(
        gaussian.log_densities(X, factors, frames), log_durations, complete=complete
    )
    if result.log_likelihood == -np.inf:
        return None
    d_means, d_covars = gaussian.log_density_gradients(
        X, result.state_posteriors, factors, covariance_type
    )
    d_eta = _duration_gradient(
        result.duration_posteriors, result.open_posteriors, log_durations, probs, complete
    )
    score_gradient = ScoreGradient(result.log_likelihood, d_means, d_covars, d_eta)
    return score_gradient, result.state_posteriors


def projected_means(means_stack, whitening):
    """Every exemplar's state means, whitened by one model: ``W_i mu_i^c``.

    Parameters
    ----------
    means_stack : array of shape (n_exemplars, n_states, n_dims)
    whitening : array of shape (n_states, n_dims, n_dims) (full) or (n_states, n_dims)

    Returns
    -------
    array of shape (n_states, n_exemplars, n_dims)
    """
    if whitening.ndim == 3:
        return np.einsum("irs,cis->icr", whitening, means_stack)
    return whitening[:, None, :] * np.swapaxes(means_stack, 0, 1)


def weight_model(projected, whitening, X, posteriors):
    """Gauss-Newton model of the log-likelihood in the weights v of all exemplars.

    With the state posteriors ``w_ti`` held fixed (the E step of EM) and the
    covariances frozen, the emission part of the expected log-likelihood is
    ``-0.5 sum_i n_i || W_i xbar_i - sum_c v_c W_i mu_i^c ||^2`` plus a constant
    (``n_i`` the state's posterior mass, ``xbar_i`` its posterior mean frame):
    a quadratic ``linear . v - 0.5 v^T quadratic v``. At the blend that gave
    the posteriors its gradient is the exact mean term of the likelihood
    gradient and its curvature the Gauss-Newton (Fisher) one. The compiled
    path computes the same sums in :func:`parametric_hmm._core.fused._weight_model`.

    Parameters
    ----------
    projected : array of shape (n_states, n_exemplars, n_dims)
        :func:`projected_means` under the same whitening.
    whitening : array of shape (n_states, n_dims, n_dims) or (n_states, n_dims)
    X : array of shape (n_frames, n_dims)
    posteriors : array of shape (n_frames, n_states)

    Returns
    -------
    linear : array of shape (n_exemplars,)
    quadratic : array of shape (n_exemplars, n_exemplars)
    """
    flat = flat_projection(projected)
    return weight_model_linear(flat, whitening, X, posteriors), weight_model_quadratic(
        flat, posteriors.sum(axis=0)
    )


def flat_projection(projected):
    """:func:`projected_means` as a matrix (n_exemplars, n_states * n_dims)."""
    n_states, n_exemplars, n_dims = projected.shape
    return projected.transpose(1, 0, 2).reshape(n_exemplars, n_states * n_dims)


def weight_model_linear(flat, whitening, X, posteriors):
    """The linear term of :func:`weight_model`, ``sum_i (W_i sum_t w_ti x_t) . W_i mu_i^c``."""
    sums = posteriors.T @ X  # (n_states, n_dims)
    if whitening.ndim == 3:
        whitened = (whitening @ sums[:, :, None])[:, :, 0]
    else:
        whitened = whitening * sums
    return flat @ whitened.ravel()


def weight_model_quadratic(flat, mass):
    """The quadratic term of :func:`weight_model`, ``sum_i n_i (W_i mu_i^c) . (W_i mu_i^d)``."""
    n_dims = flat.shape[1] // len(mass)
    return (flat * np.repeat(mass, n_dims)) @ flat.T


def uniform_segmentation(n_frames, expected_durations, *, complete=True):
    """State weights of frames shared out in proportion to the states' expected durations.

    The alignment-free start of the setting search: state i covers the
    normalised-time interval of its share of the total expected duration;
    a frame's weight for i is the overlap of its unit interval with that.

    Parameters
    ----------
    n_frames : int
    expected_durations : array of shape (n_states,)
        In frames.
    complete : bool
        ``True``: the frames are a whole movement (the shares are stretched
        to them); ``False``: its start, at the expected durations' time scale.

    Returns
    -------
    array of shape (n_frames, n_states)
        Rows sum to one (zero for prefix frames beyond the expected end).
    """
    edges = np.concatenate([[0.0], np.cumsum(expected_durations)])
    if complete:
        edges *= n_frames / edges[-1]
    t = np.arange(n_frames, dtype=float)[:, None]
    overlap = np.minimum(t + 1.0, edges[None, 1:]) - np.maximum(t, edges[None, :-1])
    return np.clip(overlap, 0.0, None)


def _duration_gradient(finished, unfinished, log_durations, probs, complete):
    """d l / d eta (duration log-weights) from the finished and unfinished visit posteriors."""
    d_log_probs = finished
    if not complete:
        survival = np.exp(kernels.log_survival(log_durations))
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
    with_model: bool = False,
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

    with_model : bool
        Also return the Gauss-Newton weight model over all exemplars
        (:func:`weight_model`).

    Returns
    -------
    log_likelihood : float
    weight_gradient : array of shape (m,)
    (linear, quadratic) : with ``with_model`` only
    """
    if BACKEND != "numba" or covariance_type != "full":
        return None
    ok, log_likelihood, gradient, linear, quadratic = fused.blended_gradient_full(
        X,
        means_stack,
        covars_stack,
        log_probs_stack,
        support_stack,
        np.asarray(indices, dtype=np.int64),
        np.asarray(weights, dtype=float),
        float(noise_variance),
        complete,
        with_model,
    )
    if not ok:
        return None
    if log_likelihood == -np.inf:
        raise ValueError(_ZERO_PROBABILITY)
    if with_model:
        return float(log_likelihood), gradient, (linear, quadratic)
    return float(log_likelihood), gradient
