"""Setting estimation of a ParametricHMM: the likelihood, its gradient and the search.

A mixin of :class:`~parametric_hmm.ParametricHMM` (docs/design.md §1.5,
§2.3-2.4): the log-likelihood of a blend and its gradient with respect to
the blend weights (with the Gauss-Newton weight model the search uses), the
alignment-free start, and :meth:`estimate`, which hands them to
:func:`parametric_hmm.search.setting_search.estimate_setting`. It works on the stacked
exemplar arrays and the layout that :class:`ParametricHMM` builds.
"""

from __future__ import annotations

import numpy as np

from .._core.gaussian import add_variance, factorize
from .._validation import check_frames
from ..exceptions import OutOfRangeError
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
from ..search.setting_search import ParameterEstimate, WeightModel, estimate_setting
from .blending import blend_covariances, blend_duration_probs, blend_means
from .likelihood_bound import bound_terms, log_likelihood_bound

__all__ = ["SettingEstimation"]


class SettingEstimation:
    """Estimating the setting of a movement (mixed into :class:`ParametricHMM`)."""

    def _weight_gradient(
        self, X, indices, weights, observation_noise=0.0, complete=True, with_model=False
    ):
        """``log P(X | blend)`` and its partial derivatives with respect to the blend weights.

        The blend is linear in the exemplar means and covariances and, in the
        log domain, in the duration log-weights, so the chain rule from
        :meth:`LeftRightHMM.score_gradient` is three dot products with the
        stacked exemplar arrays:

        ``d l / d w_c = <mu^c, dl/dmu> + <Sigma^c, dl/dSigma> + <log P^c, dl/deta>``

        (duration terms over the durations every blended exemplar allows).
        Exact wherever the covariance guard of :func:`blend_covariances` is
        inactive. ``X`` is already time-normalised (:meth:`time_normalise`).

        Returns
        -------
        log_likelihood : float
        gradient : array of shape (m,)
        model : WeightModel
            With ``with_model`` only: the Gauss-Newton model of this pass in the
            weights of all exemplars (:func:`parametric_hmm.hmm.gradient.weight_model`).
        """
        noise = float(observation_noise) ** 2
        fast = blended_gradient(
            X,
            self._means,
            self._covars,
            self._log_duration_probs,
            self._duration_support,
            indices,
            weights,
            covariance_type=self.covariance_type,
            noise_variance=noise,
            complete=complete,
            with_model=with_model,
        )
        if fast is not None:
            return (*fast[:2], WeightModel(*fast[2])) if with_model else fast
        m = len(indices)
        probs = blend_duration_probs(self._duration_probs, indices, weights)
        # log P^c on the durations every blended exemplar allows, 0 elsewhere.
        log_probs = np.where(
            self._duration_support[indices].all(axis=0), self._log_duration_probs[indices], 0.0
        ).reshape(m, -1)
        covars = blend_covariances(
            self._covars, indices, weights, self.covariance_type, self.min_covar
        )
        outcome = log_likelihood_gradient(
            X,
            blend_means(self._means, indices, weights),
            add_variance(covars, noise) if noise else covars,
            probs,
            covariance_type=self.covariance_type,
            complete=complete,
            means_stack=self._means if with_model else None,
        )
        score, model = outcome if with_model else (outcome, None)
        weight_gradient = (
            self._means[indices].reshape(m, -1) @ score.means.ravel()
            + self._covars[indices].reshape(m, -1) @ score.covars.ravel()
            + log_probs @ score.log_durations.ravel()
        )
        if with_model:
            return score.log_likelihood, weight_gradient, WeightModel(*model)
        return score.log_likelihood, weight_gradient

    def _start_model(self, X, observation_noise, complete):
        """The weight model of X under a uniform segmentation: where the search starts.

        The frames are shared out among the states in proportion to their
        expected durations (:func:`~parametric_hmm.hmm.gradient.uniform_segmentation`)
        and whitened by the states of the grid's centre blend; no pass
        over the chain is needed.
        """
        key = float(observation_noise)
        if key not in self._estimation_cache:
            layout = self._layout("full")
            centre = layout.at_grid((np.array(layout.shape, dtype=float) - 1) / 2)
            covars = blend_covariances(
                self._covars, centre.indices, centre.weights, self.covariance_type, self.min_covar
            )
            means = blend_means(self._means, centre.indices, centre.weights)
            factors = factorize(means, add_variance(covars, key**2), self.covariance_type)
            durations = np.arange(1, self._duration_probs.shape[2] + 1)
            expected = (self._duration_probs @ durations).mean(axis=0)
            flat = flat_projection(projected_means(self._means, factors.whitening))
            self._estimation_cache[key] = (factors.whitening, flat, expected)
        whitening, flat, expected = self._estimation_cache[key]
        # The segmentation and the quadratic depend on the length alone (at most the
        # longest movement's frames, so the cache stays small).
        shape = (key, len(X), complete)
        if shape not in self._estimation_cache:
            segmentation = uniform_segmentation(len(X), expected, complete=complete)
            quadratic = weight_model_quadratic(flat, segmentation.sum(axis=0))
            self._estimation_cache[shape] = segmentation, quadratic
        segmentation, quadratic = self._estimation_cache[shape]
        return WeightModel(weight_model_linear(flat, whitening, X, segmentation), quadratic)

    def log_likelihood_bound(
        self,
        X,
        *,
        observation_noise: float = 0.0,
        complete: bool = True,
        time_normalised: bool = False,
    ) -> float:
        """An upper bound on ``log P(X | model_at(p))`` over every setting the grid allows.

        No setting search can find more (:mod:`parametric_hmm.parametric.likelihood_bound`):
        :class:`~parametric_hmm.MovementRecognizer` skips the search of a
        type whose bound cannot win. It costs about a quarter of a likelihood
        pass (the terms are built once per noise level).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            A raw sequence, time-normalised first unless ``time_normalised``.
        observation_noise : float
            Tracker noise standard deviation (data units), see :meth:`estimate`.
        complete : bool
            ``False``: X is the start of a movement (prefix likelihood).
        time_normalised : bool
            X is already :meth:`time_normalise`'d (e.g. shared by several calls).

        Returns
        -------
        float
            ``inf`` for layouts other than grids, and where no finite bound
            exists (a blended covariance that can become singular).
        """
        X = self._normalised(X, complete, time_normalised)
        layout = self._layout("full")
        if not isinstance(layout, RectilinearGrid):
            return np.inf
        key = ("bound", float(observation_noise))
        if key not in self._estimation_cache:
            self._estimation_cache[key] = bound_terms(
                self._means, self._covars, self._duration_support, layout,
                self.covariance_type, self.min_covar, float(observation_noise) ** 2,
            )  # fmt: skip
        return log_likelihood_bound(self._estimation_cache[key], X, complete)

    def _normalised(self, X, complete, time_normalised):
        """X time-normalised, or checked to be so already."""
        if not time_normalised:
            return self.time_normalise(X, complete=complete)
        X = check_frames(X, n_dims=self.n_dims)
        if complete and self.n_samples is not None and len(X) != self.n_samples:
            raise ValueError(
                f"a time-normalised movement has n_samples={self.n_samples} frames, got "
                f"{len(X)}; pass time_normalised=False to resample it."
            )
        return X

    def log_likelihood_gradient(
        self,
        X,
        p,
        *,
        layout: str = "full",
        observation_noise: float = 0.0,
        complete: bool = True,
    ) -> tuple[float, np.ndarray]:
        """``log P(X | model_at(p))`` and its exact gradient with respect to p.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            A raw sequence; it is time-normalised first.
        p : array of shape (d,)
        layout : {"full", "corners"}
        observation_noise : float
            Tracker noise standard deviation (data units), see :meth:`estimate`.
        complete : bool
            ``False``: X is the start of a movement (prefix likelihood).

        Returns
        -------
        log_likelihood : float
        gradient : array of shape (d,)
        """
        X = self.time_normalise(X, complete=complete)
        interp = self.interpolation(p, layout=layout)
        value, gradient = self._weight_gradient(
            X, interp.indices, interp.weights, observation_noise, complete
        )
        return value, interp.jacobian.T @ gradient

    def estimate(
        self,
        X,
        *,
        start=None,
        search: str = "gauss-newton",
        observation_noise: float = 0.0,
        complete: bool = True,
        max_evaluations: int | None = None,
        time_normalised: bool = False,
    ) -> ParameterEstimate:
        """The setting at which X is most likely (docs/design.md §1.5).

        Maximises ``log P(X | model_at(p))`` with its exact gradient
        (:func:`parametric_hmm.search.setting_search.estimate_setting`).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            The observed movement (time-normalised internally).
        start : array of shape (d,), optional
            Starting setting; skips the start stage.
        search : {"gauss-newton", "hierarchical", "best-exemplar"}
            Grid layouts: Gauss-Newton steps from the maximum of an
            alignment-free model of X (the default), the paper's coarse-to-fine
            quasi-Newton search, or quasi-Newton from the best exemplar.
            Other layouts always search from the best exemplar.
        observation_noise : float
            Standard deviation of i.i.d. tracker noise on every coordinate
            (data units), added to the model covariances.
        complete : bool
            ``False``: X is an unfinished movement (its first frames, at the
            training frame rate); the prefix likelihood (any state at the
            end, :meth:`LeftRightHMM.score_prefix`) is maximised.
        max_evaluations : int, optional
            Likelihood passes allowed; the best setting evaluated is returned
            (``converged=False``) when they run out, with the setting the
            search would have tried next (``next_setting``, a ``start`` that
            continues it).
        time_normalised : bool
            X is already :meth:`time_normalise`'d (e.g. shared by several calls).

        Returns
        -------
        ParameterEstimate
        """
        X = self._normalised(X, complete, time_normalised)

        def objective(interp, with_model=False):
            return self._weight_gradient(
                X, interp.indices, interp.weights, observation_noise, complete, with_model
            )

        layout = self._layout("full")
        on_grid = isinstance(layout, RectilinearGrid)
        grid_start = search == "gauss-newton" and start is None and on_grid
        return estimate_setting(
            objective,
            layout,
            search=search,
            coarse=self._layout("corners") if search == "hierarchical" and on_grid else None,
            start=start,
            initial_model=self._start_model(X, observation_noise, complete) if grid_start else None,
            max_evaluations=max_evaluations,
        )

    def loglik_surface(self, X, settings, *, observation_noise: float = 0.0) -> np.ndarray:
        """``log P(X | model_at(p))`` at many settings (for plots such as the paper's Fig. 5).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        settings : array of shape (..., d)

        Returns
        -------
        array of shape (...)
            NaN where a setting lies outside the allowed range.
        """
        X = self.time_normalise(X)
        settings = np.asarray(settings, dtype=float)
        if settings.shape[-1] != self.n_parameters:
            raise ValueError(
                f"settings must end in a dimension of {self.n_parameters}, got {settings.shape}."
            )
        flat = settings.reshape(-1, self.n_parameters)
        values = np.full(len(flat), np.nan)
        for k, p in enumerate(flat):
            try:
                interp = self.interpolation(p)
            except OutOfRangeError:
                continue
            model = self.blend(interp.indices, interp.weights)
            values[k] = model.with_observation_noise(observation_noise).score(X)
        return values.reshape(settings.shape[:-1])
