"""One compiled pass from blend weights to the log-likelihood and its weight gradient.

The setting search evaluates dozens of blended full-covariance models per
movement. This kernel does, with no Python between the steps: blend the
exemplar means and covariances (plus the observation noise), factorise
(:func:`parametric_hmm._core.gaussian._whitening_loops`), emissions
(``_full_loops``, only on the frames each state can occupy), forward-backward
(:mod:`parametric_hmm._core.kernels` loop forms), the whitened moments and the gradient
through the blend,

``d l / d w_c = sum_i mu_i^c . W_i^T f_i + 0.5 < Sigma_i^c, W_i^T (S_i - n_i I) W_i >``

(``f_i``, ``S_i``: posterior-weighted first and second moments of the
whitened residuals, ``n_i`` the state's posterior mass), computed as
``sum_t w_ti u_ti`` and ``0.5 (sum_t w_ti u_ti u_ti^T - n_i W_i^T W_i)`` with
``u = Sigma_i^{-1} (x_t - mu_i)`` (:func:`_state_gradients`). The duration
term of the gradient is added at the end (it needs no pass over the frames).

Only for the numba backend and full covariances; callers use the
step-by-step path otherwise (:func:`parametric_hmm.hmm.model.log_likelihood_gradient`).
"""

from __future__ import annotations

import numpy as np

from .gaussian import _FAST, LOG_2PI, NEGLIGIBLE, _full_loops, _whitening_loops
from .jit import compile_kernel
from .kernels import (
    _backward_loops,
    _forward_loops,
    _prefix_loops,
    _segment_posteriors_loops,
    occupied_frames,
)

__all__ = ["blended_gradient_full"]


@compile_kernel(fastmath=_FAST)
def blended_gradient_full(
    X, means_stack, covars_stack, log_probs_stack, support_stack, indices, weights,
    noise_variance, complete, want_model,
):  # fmt: skip
    """Log-likelihood of X under the blended model and its gradient with respect to the weights.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    means_stack : array of shape (n_exemplars, n_states, n_dims)
    covars_stack : array of shape (n_exemplars, n_states, n_dims, n_dims)
    indices : int array of shape (m,)
        The exemplars blended.
    log_probs_stack : array of shape (n_exemplars, n_states, max_duration)
        Exemplar duration log-probabilities, 0 where impossible.
    support_stack : bool array of shape (n_exemplars, n_states, max_duration)
        Where the exemplar durations are possible.
    weights : array of shape (m,)
    noise_variance : float
        Added to every blended variance.
    complete : bool
    want_model : bool
        Also return the Gauss-Newton model of the log-likelihood in the weights
        of *all* exemplars (:func:`_weight_model`); empty arrays otherwise.

    Returns
    -------
    ok : bool
        False if a blended covariance is not positive definite or a state has
        no duration all blended exemplars allow (nothing else is valid then).
    log_likelihood : float
    gradient : array of shape (m,)
        d l / d weights: means, covariance and duration terms.
    linear : array of shape (n_exemplars,)
    quadratic : array of shape (n_exemplars, n_exemplars)
        The model ``linear . v - 0.5 v^T quadratic v`` (``want_model``).
    """
    m = indices.shape[0]
    n_model = means_stack.shape[0] if want_model else 0
    linear, quadratic = np.zeros(n_model), np.zeros((n_model, n_model))
    n_states, n_dims = means_stack.shape[1], means_stack.shape[2]
    gradient = np.zeros(m)
    probs, log_durations, log_last, log_terminal, survival = _blend_durations(
        log_probs_stack, support_stack, indices, weights, complete
    )
    if probs.shape[0] == 0:
        return False, -np.inf, gradient, linear, quadratic
    means = np.zeros((n_states, n_dims))
    covars = np.zeros((n_states, n_dims, n_dims))
    for c in range(m):
        w, e = weights[c], indices[c]
        for i in range(n_states):
            for r in range(n_dims):
                means[i, r] += w * means_stack[e, i, r]
                for s in range(r + 1):
                    covars[i, r, s] += w * covars_stack[e, i, r, s]
    for i in range(n_states):
        for r in range(n_dims):
            for s in range(r):
                covars[i, s, r] = covars[i, r, s]
    if noise_variance > 0 and np.any(weights < 0):
        # blend_covariances guards an extrapolated blend before the noise is added:
        # only a blend that needs no guard is computed here.
        if not _whitening_loops(covars)[2]:
            return False, -np.inf, gradient, linear, quadratic
    for i in range(n_states):
        for r in range(n_dims):
            covars[i, r, r] += noise_variance
    whitening, log_det, ok = _whitening_loops(covars)
    if not ok:
        return False, -np.inf, gradient, linear, quadratic
    log_normalizer = -0.5 * n_dims * LOG_2PI - log_det
    first_frame, last_frame = occupied_frames(log_durations, X.shape[0], complete)
    log_b = _full_loops(X, means, whitening, log_normalizer, first_frame, last_frame)
    alpha = _forward_loops(log_b, log_durations)
    if complete:
        log_likelihood = alpha[-1, -1]
    else:
        log_likelihood = _prefix_loops(log_b, log_last, alpha)
    if log_likelihood == -np.inf:
        return True, log_likelihood, gradient, linear, quadratic
    beta = _backward_loops(log_b, log_durations, log_last, log_terminal)
    posteriors, durations, last = _segment_posteriors_loops(
        log_b, log_durations, log_last, alpha, beta, log_likelihood
    )
    first, d_means, d_covars = _state_gradients(X, posteriors, means, whitening)
    if want_model:
        _weight_model(means_stack, means, whitening, first, posteriors, linear, quadratic)
    for i in range(n_states):
        for c in range(m):
            e = indices[c]
            total = 0.0
            for r in range(n_dims):
                total += means_stack[e, i, r] * d_means[i, r]
                total += covars_stack[e, i, r, r] * d_covars[i, r, r]
                for s in range(r):  # both symmetric: the lower triangle twice
                    total += 2.0 * covars_stack[e, i, r, s] * d_covars[i, r, s]
            gradient[c] += total
    _add_duration_gradient(
        gradient, durations, last, probs, survival, log_probs_stack, indices, complete
    )
    return True, log_likelihood, gradient, linear, quadratic


@compile_kernel(fastmath=_FAST)
def _weight_model(means_stack, means, whitening, first, posteriors, linear, quadratic):
    """Gauss-Newton model of the log-likelihood in the weights v of all exemplars.

    With the posteriors held fixed (the E step of EM) and the blended
    covariances frozen, the emission part of the expected log-likelihood is
    ``-0.5 sum_i || W_i (sum_t w_ti x_t) / n_i - W_i sum_c v_c mu_i^c ||^2 n_i``
    plus a constant: a quadratic in v, accumulated here as
    ``linear_c = sum_i a_i . W_i mu_i^c`` (``a_i = f_i + n_i W_i mu_i``, the
    whitened observation sum) and ``quadratic_cd = sum_i n_i (W_i mu_i^c) . (W_i mu_i^d)``.
    Its gradient at the current blend is the exact mean term of the
    likelihood gradient; its curvature is the Gauss-Newton (Fisher) one.
    """
    n_exemplars, n_states, n_dims = means_stack.shape
    projected = np.empty((n_exemplars, n_dims))
    observed = np.empty(n_dims)
    for i in range(n_states):
        mass = 0.0
        for t in range(posteriors.shape[0]):
            mass += posteriors[t, i]
        for r in range(n_dims):
            total = 0.0
            for s in range(r + 1):
                total += whitening[i, r, s] * means[i, s]
            observed[r] = first[i, r] + mass * total
        for c in range(n_exemplars):
            for r in range(n_dims):
                total = 0.0
                for s in range(r + 1):
                    total += whitening[i, r, s] * means_stack[c, i, s]
                projected[c, r] = total
        for c in range(n_exemplars):
            total = 0.0
            for r in range(n_dims):
                total += observed[r] * projected[c, r]
            linear[c] += total
            for d in range(c + 1):
                total = 0.0
                for r in range(n_dims):
                    total += projected[c, r] * projected[d, r]
                quadratic[c, d] += mass * total
                if d != c:
                    quadratic[d, c] += mass * total


@compile_kernel(fastmath=_FAST)
def _state_gradients(X, posteriors, means, whitening):
    """Whitened first moments and the mean and covariance gradients of every state.

    With whitened residuals ``z = W_i (x_t - mu_i)`` and ``u = W_i^T z =
    Sigma_i^{-1} (x_t - mu_i)``: ``f_i = sum_t w_ti z``, ``dl/dmu_i = sum_t w_ti u``
    and ``dl/dSigma_i = 0.5 (sum_t w_ti u u^T - n_i W_i^T W_i)``, the same as
    ``0.5 W_i^T (S_i - n_i I) W_i`` without its two matrix products per state
    (lower triangle only; frames of negligible weight skipped as in the moments).

    Returns
    -------
    first, d_means : arrays of shape (n_states, n_dims)
    d_covars : array of shape (n_states, n_dims, n_dims), lower triangle filled
    """
    n_frames, n_dims = X.shape
    n_states = means.shape[0]
    first = np.zeros((n_states, n_dims))
    d_means = np.zeros((n_states, n_dims))
    d_covars = np.zeros((n_states, n_dims, n_dims))
    residual = np.empty(n_dims)
    z = np.empty(n_dims)
    u = np.empty(n_dims)
    for i in range(n_states):
        mass = 0.0
        for t in range(n_frames):
            weight = posteriors[t, i]
            mass += weight
            if weight <= NEGLIGIBLE:
                continue
            for c in range(n_dims):
                residual[c] = X[t, c] - means[i, c]
            u[:] = 0.0
            for k in range(n_dims):
                total = 0.0
                for c in range(k + 1):
                    total += whitening[i, k, c] * residual[c]
                z[k] = total
                for s in range(k + 1):  # u = W^T z
                    u[s] += whitening[i, k, s] * total
            for r in range(n_dims):
                first[i, r] += weight * z[r]
                scaled = weight * u[r]
                d_means[i, r] += scaled
                for s in range(r + 1):
                    d_covars[i, r, s] += scaled * u[s]
        for r in range(n_dims):
            for s in range(r + 1):
                total = 0.0
                for k in range(r, n_dims):  # (W^T W)[r, s], W lower triangular
                    total += whitening[i, k, r] * whitening[i, k, s]
                d_covars[i, r, s] = 0.5 * (d_covars[i, r, s] - mass * total)
    return first, d_means, d_covars


@compile_kernel
def _blend_durations(log_probs_stack, support_stack, indices, weights, complete):
    """Log-domain blend of the duration distributions and the tables of the chain's ending.

    Returns ``probs, log_durations, log_last, log_terminal, survival``; ``probs`` has
    no rows if some state has no duration every blended exemplar allows.
    """
    n_states, max_duration = log_probs_stack.shape[1], log_probs_stack.shape[2]
    log_durations = np.full((n_states, max_duration), -np.inf)
    for i in range(n_states):
        peak = -np.inf
        for d in range(max_duration):
            possible = True
            total = 0.0
            for c in range(indices.shape[0]):
                possible = possible and support_stack[indices[c], i, d]
                total += weights[c] * log_probs_stack[indices[c], i, d]
            if possible:
                log_durations[i, d] = total
                peak = max(peak, total)
        if peak == -np.inf:
            return np.zeros((0, 0)), log_durations, log_durations, np.zeros(0), log_durations
        norm = 0.0
        for d in range(max_duration):
            norm += np.exp(log_durations[i, d] - peak)
        for d in range(max_duration):
            log_durations[i, d] -= peak + np.log(norm)
    probs = np.exp(log_durations)
    survival = np.zeros((n_states, max_duration))
    for i in range(n_states):
        running = 0.0
        for d in range(max_duration - 1, -1, -1):
            running += probs[i, d]
            survival[i, d] = running
    log_terminal = np.zeros(n_states)
    if complete:
        for i in range(n_states - 1):
            log_terminal[i] = -np.inf
        return probs, log_durations, log_durations, log_terminal, survival
    return probs, log_durations, np.log(survival), log_terminal, survival


@compile_kernel
def _add_duration_gradient(
    gradient, finished, unfinished, probs, survival, log_probs_stack, indices, complete
):  # fmt: skip
    """Add ``sum <log P^c, d l / d eta>`` to the weight gradient (see LeftRightHMM.score_gradient).

    ``d l / d log P_i(d)`` counts the finished visits of length d and, for a
    prefix, ``P_i(d) sum_{e<=d} k_i(e) / S_i(e)`` of the visit under way.
    """
    n_states, max_duration = probs.shape
    d_log = np.empty(max_duration)
    for i in range(n_states):
        running = 0.0
        total = 0.0
        for d in range(max_duration):
            value = finished[i, d]
            if complete:
                value += unfinished[i, d]
            elif survival[i, d] > 0.0:
                running += unfinished[i, d] / survival[i, d]
                value += probs[i, d] * running
            d_log[d] = value
            total += value
        for d in range(max_duration):
            d_eta = d_log[d] - probs[i, d] * total
            for c in range(indices.shape[0]):
                gradient[c] += log_probs_stack[indices[c], i, d] * d_eta
