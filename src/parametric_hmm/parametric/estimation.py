"""Setting estimation on exemplar stacks: the likelihood of a blend, its gradient, the search.

Functions of an :class:`~.exemplars.ExemplarStack` (docs/design.md §1.5,
§2.3-2.4): the log-likelihood of a blend of exemplars and its gradient with
respect to the blend weights (with the Gauss-Newton weight model the search
uses), the alignment-free start, the likelihood bound, and :func:`estimate`,
which hands them to :func:`parametric_hmm.search.estimate_setting`. Inputs
are already time-normalised; :class:`~parametric_hmm.ParametricHMM` does that.
"""

from __future__ import annotations

import numpy as np

from .._core.gaussian import add_variance, factorize
from ..hmm.gradient import (
    blended_gradient,
    flat_projection,
    log_likelihood_gradient,
    projected_means,
    uniform_segmentation,
    weight_model_linear,
    weight_model_quadratic,
)
from ..layouts.grid import RectilinearGrid
from ..search.setting_search import SettingEstimate, WeightModel, estimate_setting
from .likelihood_bound import bound_terms, log_likelihood_bound

__all__ = ["estimate", "likelihood_bound", "weight_gradient"]


def weight_gradient(
    stack, X, indices, weights, observation_noise=0.0, complete=True, with_model=False
):
    """``log P(X | blend)`` and its partial derivatives with respect to the blend weights.

    The blend is linear in the exemplar means and covariances and, in the
    log domain, in the duration log-weights, so the chain rule from
    :meth:`LeftRightHMM.score_gradient` is three dot products with the
    stacked exemplar arrays:

    ``d l / d w_c = <mu^c, dl/dmu> + <Sigma^c, dl/dSigma> + <log P^c, dl/deta>``

    (duration terms over the durations every blended exemplar allows).
    Exact wherever the covariance guard of :func:`.blending.blend_covariances`
    is inactive. The compiled pass of :func:`~parametric_hmm.hmm.gradient.blended_gradient`
    computes these sums where it applies (numba, full covariances); this
    function computes them from the blended model's gradient otherwise.

    Parameters
    ----------
    stack : ExemplarStack
    X : array of shape (n_frames, n_dims)
        Time-normalised frames.
    indices, weights : arrays of shape (m,)
        The blend (:class:`~parametric_hmm.layouts.Interpolation`).
    observation_noise : float
        Tracker noise standard deviation (data units).
    complete : bool
        ``False``: X is the start of a movement (prefix likelihood).
    with_model : bool
        Also return the Gauss-Newton model of this pass in the weights of all
        exemplars (:func:`parametric_hmm.hmm.gradient.weight_model`).

    Returns
    -------
    log_likelihood : float
    gradient : array of shape (m,)
    model : WeightModel, with ``with_model`` only
    """
    noise = float(observation_noise) ** 2
    fast = blended_gradient(
        X,
        stack.means,
        stack.covars,
        stack.log_duration_probs,
        stack.duration_support,
        indices,
        weights,
        covariance_type=stack.covariance_type,
        noise_variance=noise,
        complete=complete,
        with_model=with_model,
    )
    if fast is not None:
        return (*fast[:2], WeightModel(*fast[2])) if with_model else fast
    m = len(indices)
    blend = stack.blend(indices, weights)
    # log P^c on the durations every blended exemplar allows, 0 elsewhere.
    log_probs = np.where(
        stack.duration_support[indices].all(axis=0), stack.log_duration_probs[indices], 0.0
    ).reshape(m, -1)
    outcome = log_likelihood_gradient(
        X,
        blend.means,
        add_variance(blend.covars, noise) if noise else blend.covars,
        blend.duration_probs,
        covariance_type=stack.covariance_type,
        complete=complete,
        means_stack=stack.means if with_model else None,
    )
    score, model = outcome if with_model else (outcome, None)
    gradient = (
        stack.means[indices].reshape(m, -1) @ score.means.ravel()
        + stack.covars[indices].reshape(m, -1) @ score.covars.ravel()
        + log_probs @ score.log_durations.ravel()
    )
    if with_model:
        return score.log_likelihood, gradient, WeightModel(*model)
    return score.log_likelihood, gradient


def _start_model(stack, X, observation_noise, complete):
    """The weight model of X under a uniform segmentation: where the search starts.

    The frames are shared out among the states in proportion to their
    expected durations (:func:`~parametric_hmm.hmm.gradient.uniform_segmentation`)
    and whitened by the states of the grid's centre blend; no pass over the
    chain is needed.
    """
    key = float(observation_noise)
    if key not in stack.cache:
        layout = stack.layout
        centre = layout.at_grid((np.array(layout.shape, dtype=float) - 1) / 2)
        blend = stack.blend(centre.indices, centre.weights)
        factors = factorize(blend.means, add_variance(blend.covars, key**2), stack.covariance_type)
        expected = stack.expected_durations().mean(axis=0)
        flat = flat_projection(projected_means(stack.means, factors.whitening))
        stack.cache[key] = (factors.whitening, flat, expected)
    whitening, flat, expected = stack.cache[key]
    # The segmentation and the quadratic depend on the length alone (at most the
    # longest movement's frames, so the cache stays small).
    shape = (key, len(X), complete)
    if shape not in stack.cache:
        segmentation = uniform_segmentation(len(X), expected, complete=complete)
        quadratic = weight_model_quadratic(flat, segmentation.sum(axis=0))
        stack.cache[shape] = segmentation, quadratic
    segmentation, quadratic = stack.cache[shape]
    return WeightModel(weight_model_linear(flat, whitening, X, segmentation), quadratic)


def likelihood_bound(stack, X, observation_noise=0.0, complete=True) -> float:
    """An upper bound on ``log P(X | blend)`` over every setting the grid allows.

    ``inf`` for layouts other than grids (:mod:`.likelihood_bound`). X is
    time-normalised.
    """
    if not isinstance(stack.layout, RectilinearGrid):
        return np.inf
    key = ("bound", float(observation_noise))
    if key not in stack.cache:
        stack.cache[key] = bound_terms(
            stack.means, stack.covars, stack.duration_support, stack.layout,
            stack.covariance_type, stack.min_covar, float(observation_noise) ** 2,
        )  # fmt: skip
    return log_likelihood_bound(stack.cache[key], X, complete)


def estimate(
    stack,
    X,
    *,
    start=None,
    search="gauss-newton",
    observation_noise=0.0,
    complete=True,
    max_evaluations=None,
) -> SettingEstimate:
    """The setting at which the time-normalised X is most likely (docs/design.md §1.5).

    Maximises :func:`weight_gradient`'s likelihood over the stack's layout
    with :func:`parametric_hmm.search.estimate_setting`; the arguments are
    those of :meth:`parametric_hmm.ParametricHMM.estimate`.
    """

    def objective(interp, with_model=False):
        return weight_gradient(
            stack, X, interp.indices, interp.weights, observation_noise, complete, with_model
        )

    layout = stack.layout
    on_grid = isinstance(layout, RectilinearGrid)
    grid_start = search == "gauss-newton" and start is None and on_grid
    return estimate_setting(
        objective,
        layout,
        search=search,
        coarse=stack.exemplar_set("corners") if search == "hierarchical" and on_grid else None,
        start=start,
        initial_model=_start_model(stack, X, observation_noise, complete) if grid_start else None,
        max_evaluations=max_evaluations,
    )
