"""ParametricHMM: synchronized exemplar models interpolated over a setting space.

DESIGN.md §1.2-1.4. Training builds one *global* LeftRightHMM on every
sequence of a movement type, then one *local* model per exemplar setting
(the repetitions recorded at one setting): one EM iteration started from the
global model, whose E-step therefore assigns state i of every exemplar to the
same movement phase, followed by ``local_iter`` iterations with the means
frozen that re-estimate covariances and durations. The model for any other
setting blends the exemplar models with the weights of an exemplar layout
(:mod:`parametric_hmm.grid`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _kernels, gaussian
from .grid import OutOfRangeError, make_layout
from .hmm import LeftRightHMM, check_sequence, check_sequences
from .trajectory import (
    DEFAULT_PRIOR,
    condition,
    constraints,
    marginal_std,
    sample,
    trajectory_gaussian,
)

__all__ = ["ParameterEstimate", "ParametricHMM"]


class ParameterEstimate(NamedTuple):
    """Result of :meth:`ParametricHMM.estimate`."""

    parameter: np.ndarray
    """(d,) the estimated setting."""
    log_likelihood: float
    """``log P(X | model_at(parameter))``."""
    n_evaluations: int
    """Forward-backward passes spent."""
    converged: bool


# --------------------------------------------------------------------------
# Blending exemplar parameters (pure functions)
# --------------------------------------------------------------------------


def _weighted_sum(weights, stack):
    """sum_c w_c stack[c] for a stack of arrays (one matrix product, no tensordot overhead)."""
    return (weights @ stack.reshape(len(stack), -1)).reshape(stack.shape[1:])


def blend_means(means, indices, weights):
    """sum_c w_c mu^c, array of shape (n_states, n_dims); means is (E, n_states, n_dims)."""
    return _weighted_sum(weights, means[indices])


def blend_covariances(covars, indices, weights, covariance_type, floor):
    """sum_c w_c Sigma^c, kept positive definite when weights are negative.

    Inside a cell (all weights >= 0) the blend of positive definite matrices
    is positive definite. When extrapolating, a negative weight can make a
    state's blend indefinite; only then are that state's eigenvalues raised
    to ``floor`` (the model's covariance floor), the smallest change in the
    Frobenius norm that restores definiteness.
    """
    blended = _weighted_sum(weights, covars[indices])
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
    blended = np.where(possible, _weighted_sum(weights, logs), -np.inf)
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


def _group_settings(parameters, tol):
    """Exemplar index of every sequence: settings within tol (max-norm) share one."""
    groups = np.empty(len(parameters), dtype=np.int64)
    representatives = []
    for k, p in enumerate(parameters):
        for e, q in enumerate(representatives):
            if np.max(np.abs(p - q)) <= tol:
                groups[k] = e
                break
        else:
            groups[k] = len(representatives)
            representatives.append(p)
    return groups


# --------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------


class ParametricHMM:
    """A movement type over a continuous setting, from exemplars at a few settings.

    Parameters
    ----------
    n_states, min_duration, max_duration, covariance_type, min_covar, n_iter, tol
        As for :class:`~parametric_hmm.LeftRightHMM` (the global model). The
        default ``n_iter=100`` is twice the plain model's: on the simulated
        grasps the global model needs about 55 iterations to converge.
    n_samples : int or None
        Every sequence is time-normalised to this many frames before
        training and recognition; ``None`` uses the sequences as they are.
    local_iter : int
        Iterations with frozen means after the synchronizing EM step.
    covariance_shrinkage : float in [0, 1]
        Weight of the pooled within-exemplar state covariance in every
        local covariance, ``Sigma_local = (1 - a) Sigma_ML + a Sigma_pooled``.
        A full 21-D covariance from ten repetitions (about 50 frames per
        state) is ill-posed; shrinking toward the covariance pooled over all
        exemplars keeps it well conditioned. 0 disables it.
    layout : {"auto", "grid", "scattered", "linear"}
        How exemplar settings are blended (:func:`parametric_hmm.grid.make_layout`):
        multilinear on a detected grid, barycentric on Delaunay simplices of
        scattered settings, or an affine least-squares blend of all exemplars
        (``"linear"``: no exact interpolation, but it averages the scatter of
        single demonstrations; best on the LASA benchmark).
    extrapolation : float
        Allowed extrapolation beyond the exemplars (a fraction of a cell).
    duration_floor : float
        Minimum probability of every allowed state duration in the exemplar
        models (see :func:`floor_duration_probs`).
    setting_tol : float
        Sequences whose settings differ by at most this (max-norm, setting
        units) belong to the same exemplar, unless ``groups`` is given.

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
    layout_ : RectilinearGrid or ScatteredLayout
    point_names_ : list of str or None
    """

    def __init__(
        self,
        *,
        n_states=20,
        min_duration=4,
        max_duration=6,
        n_samples=100,
        covariance_type="full",
        min_covar=1e-6,
        n_iter=100,
        tol=1e-4,
        local_iter=3,
        covariance_shrinkage=0.5,
        layout="auto",
        extrapolation=0.1,
        duration_floor=1e-4,
        setting_tol=1e-3,
    ):
        self.n_states = n_states
        self.min_duration = min_duration
        self.max_duration = max_duration
        self.n_samples = n_samples
        self.covariance_type = covariance_type
        self.min_covar = min_covar
        self.n_iter = n_iter
        self.tol = tol
        self.local_iter = local_iter
        self.covariance_shrinkage = covariance_shrinkage
        self.layout = layout
        self.extrapolation = extrapolation
        self.duration_floor = duration_floor
        self.setting_tol = setting_tol
        self.global_model_ = None
        self.exemplar_models_ = []
        self.exemplar_settings_ = None
        self.exemplar_lengths_ = None
        self.rate_ = None
        self.layout_ = None
        self.point_names_ = None

    # -------------------------------------------------------------- training

    def _hmm(self, n_iter=None):
        return LeftRightHMM(
            n_states=self.n_states,
            min_duration=self.min_duration,
            max_duration=self.max_duration,
            covariance_type=self.covariance_type,
            min_covar=self.min_covar,
            n_iter=self.n_iter if n_iter is None else n_iter,
            tol=self.tol,
        )

    def fit(self, sequences, parameters=None, *, groups=None, rate=None, progress=False):
        """Train the global and the synchronized exemplar models.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims), or a MovementSet
            A MovementSet supplies its parameters, rate and point names.
        parameters : array of shape (K, d), d in 1..3
            The setting of every sequence.
        groups : int array of shape (K,), optional
            Exemplar of every sequence; by default sequences with settings
            within ``setting_tol`` form one exemplar.
        rate : float or array of shape (K,), optional
            Frame rate in Hz (one, or one per sequence), so synthesis can
            restore real durations. With several rates, lengths are kept in
            frames at their mean rate.
        progress : bool
            Show a progress bar over the exemplars.

        Returns
        -------
        self
        """
        point_names = None
        if hasattr(sequences, "sequences") and hasattr(sequences, "parameters"):
            if parameters is not None:
                raise TypeError("pass either a MovementSet or sequences and parameters, not both.")
            movement_set = sequences
            sequences, parameters = movement_set.sequences, movement_set.parameters
            rate = getattr(movement_set, "rates", movement_set.rate) if rate is None else rate
            point_names = list(getattr(movement_set, "point_names", None) or []) or None
        if parameters is None:
            raise TypeError("fit needs the setting of every sequence: fit(sequences, parameters).")
        sequences = check_sequences(sequences)
        parameters = self._check_parameters(parameters, len(sequences))
        if not 0.0 <= self.covariance_shrinkage <= 1.0:
            raise ValueError(
                f"covariance_shrinkage must lie in [0, 1], got {self.covariance_shrinkage!r}."
            )
        lengths = np.array([len(X) for X in sequences], dtype=float)
        if rate is not None:
            rates = np.broadcast_to(np.asarray(rate, dtype=float), lengths.shape)
            if not np.all(rates > 0):
                raise ValueError(f"rate must be a positive frame rate in Hz, got {rate!r}.")
            rate = float(rates.mean())
            lengths = lengths / rates * rate
        if groups is None:
            groups = _group_settings(parameters, self.setting_tol)
        else:
            groups = np.asarray(groups)
            if groups.shape != (len(sequences),):
                raise ValueError(f"groups must have shape ({len(sequences)},), got {groups.shape}.")
            groups = np.unique(groups, return_inverse=True)[1]
        n_exemplars = int(groups.max()) + 1
        normalised = self._normalise_all(sequences)

        global_model = self._hmm()
        global_model.fit(normalised)
        members = [np.flatnonzero(groups == e) for e in range(n_exemplars)]
        datasets = [[normalised[k] for k in rows] for rows in members]
        exemplars = self._synchronized_exemplars(global_model, datasets, progress)

        self.global_model_ = global_model
        self.exemplar_models_ = exemplars
        self.exemplar_settings_ = np.stack([parameters[rows].mean(axis=0) for rows in members])
        self.exemplar_lengths_ = np.array([lengths[rows].mean() for rows in members])
        self.rate_ = None if rate is None else float(rate)
        self.point_names_ = point_names
        self._build()
        return self

    def _synchronized_exemplars(self, global_model, datasets, progress):
        """One local model per exemplar's (time-normalised) sequences, DESIGN.md §1.2."""
        # Step 1, per exemplar: one EM step from the global model, whose
        # E-step aligns state i of every exemplar to the same phase.
        exemplars = []
        for data in datasets:
            local = self._hmm()
            local._fit_em(data, init=global_model, fixed=(), n_iter=1)
            exemplars.append(local)
        # The shrinkage target is the within-exemplar covariance pooled over
        # exemplars (weighted by their sequence counts): the global model's
        # covariances also hold the spread *between* settings, which would
        # blur exactly what recognition measures.
        counts = np.array([len(data) for data in datasets], dtype=float)
        pooled = _weighted_sum(counts / counts.sum(), np.stack([m.covars_ for m in exemplars]))
        alpha = self.covariance_shrinkage
        # Step 2: means frozen, covariances (shrunk) and durations re-estimated.
        pairs = list(zip(exemplars, datasets, strict=True))
        for local, data in _progress(pairs, progress, "exemplar models"):
            local.covars_ = (1 - alpha) * local.covars_ + alpha * pooled
            if self.local_iter > 0:
                local._fit_em(
                    data,
                    init=local,
                    fixed=("means",),
                    n_iter=self.local_iter,
                    shrinkage=(pooled, alpha),
                )
            local.duration_probs_ = floor_duration_probs(
                local.duration_probs_, self.duration_floor, *local._bounds()
            )
        return exemplars

    def _build(self):
        """Stack exemplar parameters and build the layout (after fit or load)."""
        self._means = np.stack([m.means_ for m in self.exemplar_models_])
        self._covars = np.stack([m.covars_ for m in self.exemplar_models_])
        self._duration_probs = np.stack([m.duration_probs_ for m in self.exemplar_models_])
        self.layout_ = make_layout(
            self.exemplar_settings_, self.layout, extrapolation=self.extrapolation
        )
        self._corner_layout = None

    @staticmethod
    def _check_parameters(parameters, n_sequences):
        parameters = np.asarray(parameters, dtype=float)
        if parameters.ndim == 1:
            parameters = parameters[:, None]
        if parameters.ndim != 2 or parameters.shape[0] != n_sequences:
            raise ValueError(
                f"parameters must have shape ({n_sequences}, d): one setting per sequence, "
                f"got {parameters.shape}."
            )
        if parameters.shape[1] not in (1, 2, 3):
            raise ValueError(f"settings must have 1 to 3 coordinates, got {parameters.shape[1]}.")
        if not np.all(np.isfinite(parameters)):
            raise ValueError("parameters contain NaN or infinite values.")
        return parameters

    def _normalise(self, X):
        if self.n_samples is None:
            return X
        from .datasets import resample

        return resample(X, self.n_samples)

    def _normalise_all(self, sequences):
        return [self._normalise(X) for X in sequences]

    def _check_fitted(self):
        if self.global_model_ is None:
            raise ValueError(
                "this ParametricHMM is not trained yet: call fit(sequences, parameters)."
            )

    # ---------------------------------------------------------- interpolation

    @property
    def n_dims(self):
        """Dimension of a frame (stacked point coordinates)."""
        self._check_fitted()
        return self.global_model_.n_dims

    @property
    def n_parameters(self):
        """Dimension d of the setting space."""
        self._check_fitted()
        return self.exemplar_settings_.shape[1]

    def get_layout(self, layout="full"):
        """The exemplar layout: ``"full"`` or ``"corners"`` (outermost exemplars only)."""
        self._check_fitted()
        if layout == "full":
            return self.layout_
        if layout == "corners":
            if self._corner_layout is None:
                self._corner_layout = self.layout_.corners()
            return self._corner_layout
        raise ValueError(f"layout must be 'full' or 'corners', got {layout!r}.")

    def interpolation(self, p, *, clip=False, layout="full"):
        """Exemplar indices, weights and their gradient at setting p."""
        return self.get_layout(layout).interpolate(p, clip=clip)

    def blend(self, indices, weights, *, observation_noise=0.0):
        """The LeftRightHMM blending the given exemplars with the given weights.

        ``observation_noise`` (standard deviation, data units) is added to
        every state covariance as ``sigma^2 I``: the exact likelihood of data
        observed with independent Gaussian tracker noise.
        """
        model = self._hmm()
        model.means_ = blend_means(self._means, indices, weights)
        covars = blend_covariances(
            self._covars, indices, weights, self.covariance_type, self.min_covar
        )
        if observation_noise:
            noise = float(observation_noise) ** 2
            covars = covars + (noise * np.eye(self.n_dims) if covars.ndim == 3 else noise)
        model.covars_ = covars
        model.duration_probs_ = blend_duration_probs(self._duration_probs, indices, weights)
        return model

    def prepare(self, X):
        """Validate a sequence and time-normalise it to ``n_samples`` frames."""
        return self._normalise(check_sequence(X, self.n_dims))

    def weight_gradient(self, X, indices, weights, *, observation_noise=0.0):
        """``log P(X | blend)`` and its partial derivatives with respect to the blend weights.

        By Fisher's identity the gradient of a log-likelihood is the
        posterior expectation of the gradient of the complete-data log
        density, so one forward-backward pass gives it exactly:
        for state i with posterior mass ``n_i``, whitened residuals
        ``z_t = W_i (x_t - mu_i)`` and ``Sigma_i^{-1} = W_i^T W_i``,

        ``d l / d w_c = sum_i [ mu_i^c . W_i^T sum_t g_ti z_t
        + 0.5 < W_i^T (sum_t g_ti z_t z_t^T - n_i I) W_i , Sigma_i^c >
        + sum_d (xi_i(d) - P_i(d)) log P_i^c(d) ]``

        (the last term from the log-domain blend of the durations). Exact
        wherever the covariance guard of :func:`blend_covariances` is inactive.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            A time-normalised sequence (see :meth:`prepare`).
        indices, weights : arrays of shape (m,)

        Returns
        -------
        log_likelihood : float
        gradient : array of shape (m,)
        """
        model = self.blend(indices, weights, observation_noise=observation_noise)
        factors, log_durations = model._inference_args()
        result = _kernels.forward_backward(gaussian.log_densities(X, factors), log_durations)
        if result.log_likelihood == -np.inf:
            return -np.inf, np.zeros(len(indices))
        gamma = result.state_posteriors  # (T, N)
        mass = gamma.sum(axis=0)
        whitening = factors.whitening
        z_sum, zz_sum = gaussian.whitened_moments(X, gamma, factors)
        m = len(indices)
        if whitening.ndim == 3:
            first = np.einsum("ir,irs->is", z_sum, whitening)  # Sigma^{-1} sum g (x - mu)
            zz_sum[:, np.arange(self.n_dims), np.arange(self.n_dims)] -= mass[:, None]
            curvature = np.swapaxes(whitening, 1, 2) @ zz_sum @ whitening
            covariance_term = 0.5 * (self._covars[indices].reshape(m, -1) @ curvature.reshape(-1))
        else:
            first = z_sum * whitening
            diagonal = (zz_sum - mass[:, None]) * whitening**2  # (N, D)
            exemplar = self._covars[indices]
            if self.covariance_type == "spherical":
                covariance_term = 0.5 * (exemplar @ diagonal.sum(axis=1))
            else:
                covariance_term = 0.5 * (exemplar.reshape(m, -1) @ diagonal.reshape(-1))
        mean_term = self._means[indices].reshape(m, -1) @ first.reshape(-1)
        chosen = self._duration_probs[indices]
        possible = np.all(chosen > 0, axis=0)
        with np.errstate(divide="ignore"):
            logs = np.where(possible, np.log(np.where(possible, chosen, 1.0)), 0.0)
        excess = result.duration_posteriors - model.duration_probs_
        duration_term = logs.reshape(m, -1) @ excess.reshape(-1)
        return result.log_likelihood, mean_term + covariance_term + duration_term

    def log_likelihood_gradient(self, X, p, *, layout="full", observation_noise=0.0):
        """``log P(X | model_at(p))`` and its exact gradient with respect to p.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            A raw sequence; it is time-normalised first.
        p : array of shape (d,)

        Returns
        -------
        log_likelihood : float
        gradient : array of shape (d,)
        """
        X = self.prepare(X)
        interp = self.interpolation(p, layout=layout)
        value, gradient = self.weight_gradient(
            X, interp.indices, interp.weights, observation_noise=observation_noise
        )
        return value, interp.jacobian.T @ gradient

    def model_at(self, p, *, clip=False, layout="full"):
        """The LeftRightHMM interpolated at setting p (DESIGN.md §1.3).

        Parameters
        ----------
        p : array of shape (d,)
            Setting in the units of the training parameters.
        clip : bool
            Outside the allowed extrapolation, use the nearest allowed
            setting instead of raising.
        layout : {"full", "corners"}

        Raises
        ------
        OutOfRangeError
            If p lies outside the allowed range and ``clip`` is False.
        """
        weights = self.interpolation(p, clip=clip, layout=layout)
        return self.blend(weights.indices, weights.weights)

    # ------------------------------------------------------------ recognition

    def estimate(self, X, *, start=None, hierarchical=True, observation_noise=0.0):
        """The setting at which X is most likely (DESIGN.md §1.5).

        See :func:`parametric_hmm.recognition.estimate_parameter`.

        Returns
        -------
        ParameterEstimate
        """
        from .recognition import estimate_parameter

        return estimate_parameter(
            self, X, start=start, hierarchical=hierarchical, observation_noise=observation_noise
        )

    def loglik_surface(self, X, settings, *, observation_noise=0.0):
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
        X = self.prepare(X)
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
            model = self.blend(interp.indices, interp.weights, observation_noise=observation_noise)
            values[k] = model.score(X)
        return values.reshape(settings.shape[:-1])

    # -------------------------------------------------------------- synthesis

    def trajectory_distribution(
        self, p, *, n_frames=None, rate=None, durations=None, clip=False, prior=DEFAULT_PRIOR
    ):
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

        Returns
        -------
        TrajectoryGaussian
        """
        interp = self.interpolation(p, clip=clip)
        model = self.blend(interp.indices, interp.weights)
        if n_frames is None and durations is None:
            length = float(interp.weights @ self.exemplar_lengths_[interp.indices])
            if rate is not None:
                if self.rate_ is None:
                    raise ValueError(
                        "the training frame rate is unknown (fit without rate=): "
                        "give n_frames instead of rate."
                    )
                length *= rate / self.rate_
            n_frames = max(2, round(length))
        probs = model.duration_probs_
        expected = probs @ np.arange(1, probs.shape[1] + 1)
        covariances = gaussian.as_full(model.covars_, self.covariance_type, self.n_dims)
        return trajectory_gaussian(
            model.means_, covariances, expected, n_frames, durations=durations, prior=prior
        )

    def synthesize(
        self,
        p,
        *,
        start=None,
        goal=None,
        via=None,
        n_frames=None,
        rate=None,
        durations=None,
        return_std=False,
        clip=False,
        prior=DEFAULT_PRIOR,
    ):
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
        n_frames, rate, durations, clip, prior
            As for :meth:`trajectory_distribution`.
        return_std : bool
            Also return the conditional marginal standard deviations (0 at
            constrained coordinates).

        Returns
        -------
        trajectory : array of shape (n_frames, n_dims)
        std : array of shape (n_frames, n_dims), only with ``return_std``
        """
        distribution = self.trajectory_distribution(
            p, n_frames=n_frames, rate=rate, durations=durations, clip=clip, prior=prior
        )
        conditioned = condition(
            distribution,
            *constraints(*distribution.mean.shape, start=start, goal=goal, via=via),
        )
        if return_std:
            return conditioned.mean, marginal_std(distribution, conditioned)
        return conditioned.mean

    def sample_trajectories(
        self,
        p,
        n_samples=1,
        *,
        start=None,
        goal=None,
        via=None,
        n_frames=None,
        rate=None,
        durations=None,
        clip=False,
        prior=DEFAULT_PRIOR,
        random_state=None,
    ):
        """Smooth random movements at setting p, spread as the demonstrations there.

        Draws of :meth:`trajectory_distribution` conditioned as in
        :meth:`synthesize` (every draw passes exactly through the given points).

        Returns
        -------
        array of shape (n_samples, n_frames, n_dims)
        """
        if int(n_samples) != n_samples or n_samples < 1:
            raise ValueError(f"n_samples must be a positive integer, got {n_samples!r}.")
        distribution = self.trajectory_distribution(
            p, n_frames=n_frames, rate=rate, durations=durations, clip=clip, prior=prior
        )
        conditioned = condition(
            distribution,
            *constraints(*distribution.mean.shape, start=start, goal=goal, via=via),
        )
        rng = np.random.default_rng(random_state)
        return sample(distribution, conditioned, int(n_samples), rng)


def _progress(items, enabled, description):
    if not enabled:
        return items
    from tqdm.auto import tqdm

    return tqdm(items, desc=description, unit="exemplar")
