"""ParametricHMM: synchronized exemplar models interpolated over a setting space.

docs/design.md §1.2-1.5. :class:`~.exemplar_model.ExemplarModel` trains the
exemplar models and blends them at a setting; the methods here estimate the
setting of a movement (:mod:`.estimation`) and synthesize movements
(:mod:`.synthesis`), both functions of the fitted
:class:`~.exemplars.ExemplarStack`.
"""

from __future__ import annotations

import numpy as np

from .._core.blas import serial_blas
from .._validation import check_count, check_frames
from ..exceptions import OutOfRangeError
from ..search.setting_search import SettingEstimate
from ..trajectory import DEFAULT_PRIOR, marginal_std, sample
from . import estimation, synthesis
from .exemplar_model import ExemplarModel

__all__ = ["ParametricHMM", "SettingEstimate"]


class ParametricHMM(ExemplarModel):
    """A movement type over a continuous setting, from exemplars at a few settings.

    Parameters
    ----------
    n_states, min_duration, max_duration
        As for :class:`~parametric_hmm.LeftRightHMM` (the global model).
    n_samples : int or None
        Every sequence is time-normalised to this many frames before
        training and recognition; ``None`` uses the sequences as they are.
    covariance_type, min_covar, n_iter, tol
        As for :class:`~parametric_hmm.LeftRightHMM` (the global model). The
        default ``n_iter=100`` is twice the plain model's: on the simulated
        grasps the global model needs about 55 iterations to converge.
    local_iter : int
        Iterations with frozen means after the synchronizing EM step.
    covariance_shrinkage : float in [0, 1]
        Weight of the pooled within-exemplar state covariance in every
        local covariance, ``Sigma_local = (1 - a) Sigma_ML + a Sigma_pooled``.
        A full 21-D covariance from ten repetitions (about 50 frames per
        state) is ill-posed; shrinking toward the covariance pooled over all
        exemplars keeps it well conditioned. 0 disables it.
    layout : {"auto", "grid", "scattered", "linear"}
        How exemplar settings are blended (:func:`parametric_hmm.layouts.make_layout`):
        multilinear on a detected grid, barycentric on Delaunay simplices of
        scattered settings, or an affine least-squares blend of all exemplars
        (``"linear"``: no exact interpolation, but it averages the scatter of
        single demonstrations; best on the LASA benchmark).
    ridge : float >= 0 or "loo"
        Only with ``layout="linear"``: penalty on the slope of its affine fit
        (:class:`~parametric_hmm.layouts.LinearLayout`), relative to the spread
        of the exemplar settings, so it has no units. It shrinks the slope
        toward the exemplars' mean (the weights still sum to one), which
        lowers the variance of a regression on a few noisy exemplars; 0 is
        the plain least-squares fit. ``"loo"`` chooses it at fit time: the
        candidate of :func:`~parametric_hmm.layouts.loo_ridge` (0 and 1e-3..1e3)
        that best predicts each exemplar model's state means from the
        others' by exact leave-one-out (best on the LASA benchmark).
    extrapolation : float
        Allowed extrapolation beyond the exemplars (a fraction of a cell).
    duration_floor : float
        Minimum probability of every allowed state duration in the exemplar
        models (see :func:`floor_duration_probs`).
    setting_tol : float
        Sequences whose settings differ by at most this (max-norm, setting
        units) belong to the same exemplar, unless ``groups`` is given.
    n_jobs : int, optional
        Threads for training (``-1``: every core, joblib's convention): the
        global model's E-steps over sequences and the exemplar models. The
        models are identical to the serial ones.

    Attributes
    ----------
    global_model_ : LeftRightHMM
    exemplar_models_ : list of LeftRightHMM
    exemplar_settings_ : array of shape (n_exemplars, d)
        Mean setting of each exemplar's sequences.
    exemplar_lengths_ : array of shape (n_exemplars,)
        Mean original length of each exemplar's sequences, in frames.
    rate_ : float or None
        Frame rate of the training data (Hz), if known.
    layout_ : RectilinearGrid, ScatteredLayout or LinearLayout
    ridge_ : float
        The slope penalty ``layout_`` uses: ``ridge``, or the value ``"loo"``
        chose (0 for the other layouts).
    point_names_ : list of str or None

    The fitted attributes exist only after :meth:`fit` (or
    :meth:`from_exemplars`, or loading a model file).
    """

    # ------------------------------------------------------------ estimation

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
    ) -> SettingEstimate:
        """The setting at which X is most likely (docs/design.md §1.5).

        Maximises ``log P(X | model_at(p))`` with its exact gradient
        (:func:`parametric_hmm.search.estimate_setting`).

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
        SettingEstimate
        """
        X = self._normalised(X, complete, time_normalised)
        return estimation.estimate(
            self._fitted_stack(),
            X,
            start=start,
            search=search,
            observation_noise=observation_noise,
            complete=complete,
            max_evaluations=max_evaluations,
        )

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
            X is already :meth:`time_normalise`'d.

        Returns
        -------
        float
            ``inf`` for layouts other than grids, and where no finite bound
            exists (a blended covariance that can become singular).
        """
        X = self._normalised(X, complete, time_normalised)
        return estimation.likelihood_bound(self._fitted_stack(), X, observation_noise, complete)

    def log_likelihood_gradient(
        self,
        X,
        p,
        *,
        exemplars: str = "all",
        observation_noise: float = 0.0,
        complete: bool = True,
        layout=None,
    ) -> tuple[float, np.ndarray]:
        """``log P(X | model_at(p))`` and its exact gradient with respect to p.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            A raw sequence; it is time-normalised first.
        p : array of shape (d,)
        exemplars
            As for :meth:`interpolation`.
        observation_noise : float
            Tracker noise standard deviation (data units), see :meth:`estimate`.
        complete : bool
            ``False``: X is the start of a movement (prefix likelihood).
        layout
            As for :meth:`interpolation`.

        Returns
        -------
        log_likelihood : float
        gradient : array of shape (d,)
        """
        X = self.time_normalise(X, complete=complete)
        interp = self.interpolation(p, exemplars=exemplars, layout=layout)
        value, gradient = estimation.weight_gradient(
            self._stack, X, interp.indices, interp.weights, observation_noise, complete
        )
        return value, interp.jacobian.T @ gradient

    def loglik_surface(self, X, settings, *, observation_noise: float = 0.0) -> np.ndarray:
        """``log P(X | model_at(p))`` at many settings (for plots such as the paper's Fig. 5).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        settings : array of shape (..., d)
        observation_noise : float
            Tracker noise standard deviation (data units), see :meth:`estimate`.

        Returns
        -------
        array of shape (...)
            NaN where a setting lies outside the allowed range.
        """
        X = self.time_normalise(X)
        settings = np.asarray(settings, dtype=float)
        d = self.n_setting_dims
        if settings.shape[-1] != d:
            raise ValueError(f"settings must end in a dimension of {d}, got {settings.shape}.")
        flat = settings.reshape(-1, d)
        values = np.full(len(flat), np.nan)
        for k, p in enumerate(flat):
            try:
                interp = self.interpolation(p)
            except OutOfRangeError:
                continue
            model = self.blend(interp.indices, interp.weights)
            values[k] = model.with_observation_noise(observation_noise).score(X)
        return values.reshape(settings.shape[:-1])

    # ------------------------------------------------------------- synthesis

    def trajectory_distribution(
        self, p, *, n_frames=None, rate=None, durations=None, clip=False,
        prior=DEFAULT_PRIOR, timing="setting",
    ):  # fmt: skip
        """The Gaussian over the whole movement at setting p (:mod:`parametric_hmm.trajectory`).

        Parameters
        ----------
        p : array of shape (d,)
        n_frames : int, optional
            Output length; by default the exemplars' original lengths
            interpolated at p (converted to ``rate`` if given).
        rate : float, optional
            Output frame rate (Hz); needs the training rate to be known.
        durations : int array of shape (n_states,), optional
            Output frames per state instead of the expected durations
            (``n_frames`` is then their sum).
        clip : bool
            As for :meth:`model_at`.
        prior : TrajectoryPrior
            Smoothing time of the mean and correlation time of the deviations.
        timing : {"setting", "average"}
            ``"setting"``: the expected state durations and length of
            ``model_at(p)``. ``"average"``: those of every exemplar averaged,
            the same at every setting, for movements whose timing varies from
            demonstration to demonstration but not with the setting.

        Returns
        -------
        TrajectoryGaussian
        """
        if timing not in synthesis.TIMINGS:
            raise ValueError(f"timing must be 'setting' or 'average', got {timing!r}.")
        interp = self.interpolation(p, clip=clip)
        scale = 1.0
        if rate is not None and n_frames is None and durations is None:
            if self.rate_ is None:
                raise ValueError(
                    "the training frame rate is unknown (fit without rate=): "
                    "give n_frames instead of rate."
                )
            scale = rate / self.rate_
        return synthesis.trajectory_distribution(
            self._stack, interp, self.exemplar_lengths_, n_frames=n_frames,
            length_scale=scale, durations=durations, prior=prior, timing=timing,
        )  # fmt: skip

    @serial_blas
    def synthesize(
        self, p, *, start=None, goal=None, via=None, n_frames=None, rate=None, durations=None,
        return_std=False, clip=False, prior=DEFAULT_PRIOR, timing="setting",
    ):  # fmt: skip
        """The movement at setting p, optionally through a given start, goal and via points.

        The mean of :meth:`trajectory_distribution`: the blended state means
        on their expected-duration frames, tracked with minimum jerk, and
        conditioned exactly on the given points (the free coordinates follow
        the model's correlations: a start of the hand moves the elbow too).

        Parameters
        ----------
        p : array of shape (d,)
        start, goal : array of shape (n_dims,), optional
            First / last frame, in data units; NaN where a coordinate is free.
        via : list of (fraction, array of shape (n_dims,)), optional
            Points to pass, at the frame nearest ``fraction * (n_frames - 1)``.
        n_frames, rate, durations
            As for :meth:`trajectory_distribution`.
        return_std : bool
            Also return the conditional marginal standard deviations (0 at
            constrained coordinates).
        clip, prior, timing
            As for :meth:`trajectory_distribution`.

        Returns
        -------
        trajectory : array of shape (n_frames, n_dims)
        std : array of shape (n_frames, n_dims), only with ``return_std``
        """
        distribution = self.trajectory_distribution(
            p, n_frames=n_frames, rate=rate, durations=durations, clip=clip, prior=prior,
            timing=timing,
        )  # fmt: skip
        given = synthesis.conditioned(distribution, start=start, goal=goal, via=via)
        if return_std:
            return given.mean, marginal_std(distribution, given)
        return given.mean

    @serial_blas
    def sample_trajectories(
        self, p, n_samples=1, *, start=None, goal=None, via=None, n_frames=None, rate=None,
        durations=None, clip=False, prior=DEFAULT_PRIOR, timing="setting", random_state=None,
    ):  # fmt: skip
        """Smooth random movements at setting p, spread as the demonstrations there.

        Draws of :meth:`trajectory_distribution` conditioned as in
        :meth:`synthesize` (every draw passes exactly through the given points).

        Parameters
        ----------
        p : array of shape (d,)
        n_samples : int
            Number of movements.
        start, goal, via
            As for :meth:`synthesize`.
        n_frames, rate, durations, clip, prior, timing
            As for :meth:`trajectory_distribution`.
        random_state : int or numpy Generator, optional

        Returns
        -------
        array of shape (n_samples, n_frames, n_dims)
        """
        n_samples = check_count(n_samples, "n_samples")
        distribution = self.trajectory_distribution(
            p, n_frames=n_frames, rate=rate, durations=durations, clip=clip, prior=prior,
            timing=timing,
        )  # fmt: skip
        given = synthesis.conditioned(distribution, start=start, goal=goal, via=via)
        return sample(distribution, given, n_samples, np.random.default_rng(random_state))
