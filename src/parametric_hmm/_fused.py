"""One compiled pass from blend weights to the log-likelihood and its weight gradient.

The setting search evaluates dozens of blended full-covariance models per
movement. This kernel does, with no Python between the steps: blend the
exemplar means and covariances (plus the observation noise), factorise
(:func:`parametric_hmm.gaussian._whitening_loops`), emissions
(``_full_loops``), forward-backward (:mod:`parametric_hmm._kernels` loop
forms), the whitened moments and the gradient through the blend,

``d l / d w_c = sum_i mu_i^c . W_i^T f_i + 0.5 < Sigma_i^c, W_i^T (S_i - n_i I) W_i >``

(``f_i``, ``S_i``: posterior-weighted first and second moments of the
whitened residuals, ``n_i`` the state's posterior mass). The duration term
of the gradient is left to the caller (it needs no pass over the frames).

Only for the numba backend and full covariances; callers use the
step-by-step path otherwise (:func:`parametric_hmm.hmm.log_likelihood_gradient`).
"""

from __future__ import annotations

import numpy as np

from ._jit import compile_kernel
from ._kernels import (
    _backward_loops,
    _forward_loops,
    _prefix_loops,
    _segment_posteriors_loops,
)
from .gaussian import _FAST, LOG_2PI, _full_loops, _full_moments_loops, _whitening_loops

__all__ = ["blended_gradient_full"]


@compile_kernel(fastmath=_FAST)
def blended_gradient_full(
    X, means_stack, covars_stack, indices, weights, noise_variance, log_durations, log_last,
    log_terminal, complete,
):  # fmt: skip
    """Log-likelihood of X under the blended model and its means/covariance weight gradient.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
    means_stack : array of shape (n_exemplars, n_states, n_dims)
    covars_stack : array of shape (n_exemplars, n_states, n_dims, n_dims)
    indices : int array of shape (m,)
        The exemplars blended.
    weights : array of shape (m,)
    noise_variance : float
        Added to every blended variance.
    log_durations : array of shape (n_states, max_duration)
        Log duration table of the blended model.
    log_last, log_terminal
        As :func:`parametric_hmm._kernels.complete_ending` or ``prefix_ending``.
    complete : bool

    Returns
    -------
    ok : bool
        False if a blended covariance is not positive definite (nothing else is valid).
    log_likelihood : float
    gradient : array of shape (m,)
        The means and covariance terms of d l / d weights.
    duration_posteriors, open_posteriors : arrays of shape (n_states, max_duration)
    """
    m = indices.shape[0]
    n_states, n_dims = means_stack.shape[1], means_stack.shape[2]
    max_duration = log_durations.shape[1]
    gradient = np.zeros(m)
    durations = np.zeros((n_states, max_duration))
    last = np.zeros((n_states, max_duration))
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
            covars[i, r, r] += noise_variance
            for s in range(r):
                covars[i, s, r] = covars[i, r, s]
    whitening, log_det, ok = _whitening_loops(covars)
    if not ok:
        return False, -np.inf, gradient, durations, last
    log_normalizer = -0.5 * n_dims * LOG_2PI - log_det
    log_b = _full_loops(X, means, whitening, log_normalizer)
    alpha = _forward_loops(log_b, log_durations)
    if complete:
        log_likelihood = alpha[-1, -1]
    else:
        log_likelihood = _prefix_loops(log_b, log_last, alpha)
    if log_likelihood == -np.inf:
        return True, log_likelihood, gradient, durations, last
    beta = _backward_loops(log_b, log_durations, log_last, log_terminal)
    posteriors, durations, last = _segment_posteriors_loops(
        log_b, log_durations, log_last, alpha, beta, log_likelihood
    )
    first, second = _full_moments_loops(X, posteriors, means, whitening)
    d_mean = np.empty(n_dims)
    product = np.empty((n_dims, n_dims))
    d_covar = np.empty((n_dims, n_dims))
    for i in range(n_states):
        mass = 0.0
        for t in range(X.shape[0]):
            mass += posteriors[t, i]
        for r in range(n_dims):
            second[i, r, r] -= mass
        # d_mean = W^T f ; d_covar = 0.5 W^T (S - n I) W, W lower triangular;
        # loops ordered so the innermost runs over contiguous rows.
        d_mean[:] = 0.0
        product[:, :] = 0.0
        d_covar[:, :] = 0.0
        for k in range(n_dims):
            f = first[i, k]
            for s in range(k + 1):
                d_mean[s] += whitening[i, k, s] * f
        for r in range(n_dims):  # product = (S - n I) W
            for k in range(n_dims):
                a = second[i, r, k]
                for s in range(k + 1):
                    product[r, s] += a * whitening[i, k, s]
        for k in range(n_dims):  # d_covar = 0.5 W^T product
            for r in range(k + 1):
                a = 0.5 * whitening[i, k, r]
                for s in range(n_dims):
                    d_covar[r, s] += a * product[k, s]
        for c in range(m):
            e = indices[c]
            total = 0.0
            for r in range(n_dims):
                total += means_stack[e, i, r] * d_mean[r]
                for s in range(n_dims):
                    total += covars_stack[e, i, r, s] * d_covar[r, s]
            gradient[c] += total
    return True, log_likelihood, gradient, durations, last
