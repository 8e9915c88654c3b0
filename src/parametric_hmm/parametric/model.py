"""ParametricHMM: synchronized exemplar models interpolated over a setting space.

docs/design.md §1.2-1.4. Training builds one *global* LeftRightHMM on every
sequence of a movement type, then one *local* model per exemplar setting
(the repetitions recorded at one setting): one EM iteration started from the
global model, whose E-step therefore assigns state i of every exemplar to the
same movement phase, followed by ``local_iter`` iterations with the means
frozen that re-estimate covariances and durations. The model for any other
setting blends the exemplar models with the weights of an exemplar layout
(:mod:`parametric_hmm.layouts.grid`).
"""

from __future__ import annotations

import numpy as np

from .._validation import check_frames, check_nonnegative, check_sequences
from ..base import ParamsMixin
from ..execution.local import Each, map_chunks
from ..hmm.model import LeftRightHMM
from ..layouts.choice import LAYOUTS, make_layout
from ..layouts.linear import loo_ridge
from ..preprocessing.resampling import resample
from ..preprocessing.settings import group_settings
from ..search.setting_search import ParameterEstimate
from .blending import (
    blend_covariances,
    blend_duration_probs,
    blend_means,
    floor_duration_probs,
    weighted_sum,
)
from .estimation import SettingEstimation
from .synthesis import Synthesis

__all__ = ["ParameterEstimate", "ParametricHMM"]


# --------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------


class ParametricHMM(SettingEstimation, Synthesis, ParamsMixin):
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
        How exemplar settings are blended (:func:`parametric_hmm.layouts.grid.make_layout`):
        multilinear on a detected grid, barycentric on Delaunay simplices of
        scattered settings, or an affine least-squares blend of all exemplars
        (``"linear"``: no exact interpolation, but it averages the scatter of
        single demonstrations; best on the LASA benchmark).
    ridge : float >= 0 or "loo"
        Only with ``layout="linear"``: penalty on the slope of its affine fit
        (:class:`~parametric_hmm.layouts.grid.LinearLayout`), relative to the spread
        of the exemplar settings, so it has no units. It shrinks the slope
        toward the exemplars' mean (the weights still sum to one), which
        lowers the variance of a regression on a few noisy exemplars; 0 is
        the plain least-squares fit. ``"loo"`` chooses it at fit time: the
        candidate of :func:`~parametric_hmm.layouts.grid.loo_ridge` (0 and 1e-3..1e3)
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
    """

    def __init__(
        self,
        *,
        n_states: int = 20,
        min_duration: int | np.ndarray = 4,
        max_duration: int | np.ndarray = 6,
        n_samples: int | None = 100,
        covariance_type: str = "full",
        min_covar: float = 1e-6,
        n_iter: int = 100,
        tol: float = 1e-4,
        local_iter: int = 3,
        covariance_shrinkage: float = 0.5,
        layout: str = "auto",
        ridge: float | str = 0.0,
        extrapolation: float = 0.1,
        duration_floor: float = 1e-4,
        setting_tol: float = 1e-3,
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
        self.ridge = ridge
        self.extrapolation = extrapolation
        self.duration_floor = duration_floor
        self.setting_tol = setting_tol
        self.global_model_ = None
        self.exemplar_models_ = []
        self.exemplar_settings_ = None
        self.exemplar_lengths_ = None
        self.rate_ = None
        self.layout_ = None
        self.ridge_ = None
        self.point_names_ = None
        self._means = self._covars = self._duration_probs = None
        self._duration_support = self._log_duration_probs = None
        self._corner_layout = None
        self._roots = None
        self._estimation_cache = {}  # start models and bound terms, per noise level
        self._prefix_scale = None  # (mean exemplar length, longest movement) of prefix_length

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

    def _check_hyperparameters(self):
        """Raise a clear error for a bad hyperparameter before any training is spent."""
        low, high = self._hmm()._bounds()
        if self.n_samples is not None:
            shortest, longest = int(low.sum()), int(high.sum())
            if not isinstance(self.n_samples, (int, np.integer)) or not (
                shortest <= self.n_samples <= longest
            ):
                raise ValueError(
                    f"n_samples must be None or an integer the model can produce "
                    f"({shortest}..{longest} frames for {self.n_states} states x "
                    f"{self.min_duration}..{self.max_duration}), got {self.n_samples!r}."
                )
        if not isinstance(self.local_iter, (int, np.integer)) or self.local_iter < 0:
            raise ValueError(f"local_iter must be an integer >= 0, got {self.local_iter!r}.")
        if not 0.0 <= self.covariance_shrinkage <= 1.0:
            raise ValueError(
                f"covariance_shrinkage must lie in [0, 1], got {self.covariance_shrinkage!r}."
            )
        if self.layout not in LAYOUTS:
            raise ValueError(f"layout must be one of {LAYOUTS}, got {self.layout!r}.")
        if self._check_ridge() != 0 and self.layout != "linear":
            raise ValueError(
                f"ridge={self.ridge!r} penalises the slope of the linear layout, but "
                f"layout={self.layout!r}: pass layout='linear' to use it, or leave ridge at 0."
            )
        if not self.extrapolation >= 0:
            raise ValueError(f"extrapolation must be >= 0, got {self.extrapolation!r}.")
        if not 0.0 <= self.duration_floor < 1.0:
            raise ValueError(f"duration_floor must lie in [0, 1), got {self.duration_floor!r}.")
        if not self.setting_tol >= 0:
            raise ValueError(f"setting_tol must be >= 0, got {self.setting_tol!r}.")

    def _check_ridge(self):
        """``ridge`` as ``"loo"`` or a float >= 0, or a ValueError saying what it may be."""
        if isinstance(self.ridge, str) and self.ridge == "loo":
            return "loo"
        return check_nonnegative(self.ridge, "ridge", alternative="'loo'")

    def _choose_ridge(self):
        """The layout's slope penalty for the fitted exemplars (``ridge_``)."""
        ridge = self._check_ridge()
        if ridge != "loo":
            return ridge
        means = np.stack([m.means_ for m in self.exemplar_models_])
        return loo_ridge(self.exemplar_settings_, means)

    def fit(
        self,
        sequences,
        parameters=None,
        *,
        groups=None,
        rate=None,
        progress: bool = False,
        n_jobs: int | None = None,
    ) -> ParametricHMM:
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
        n_jobs : int, optional
            Threads (``-1``: every core) for the global model's E-steps (the
            sequences' passes) and for the exemplar models; the models are
            identical to the serial ones.

        Returns
        -------
        self
        """
        self._check_hyperparameters()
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
        lengths = np.array([len(X) for X in sequences], dtype=float)
        if rate is not None:
            rates = np.broadcast_to(np.asarray(rate, dtype=float), lengths.shape)
            if not np.all(rates > 0):
                raise ValueError(f"rate must be a positive frame rate in Hz, got {rate!r}.")
            rate = float(rates.mean())
            lengths = lengths / rates * rate
        if groups is None:
            groups = group_settings(parameters, self.setting_tol).index
        else:
            groups = np.asarray(groups)
            if groups.shape != (len(sequences),):
                raise ValueError(f"groups must have shape ({len(sequences)},), got {groups.shape}.")
            groups = np.unique(groups, return_inverse=True)[1]
        n_exemplars = int(groups.max()) + 1
        normalised = self._normalise_all(sequences)

        global_model = self._hmm()
        global_model.fit(normalised, n_jobs=n_jobs)
        members = [np.flatnonzero(groups == e) for e in range(n_exemplars)]
        datasets = [[normalised[k] for k in rows] for rows in members]
        exemplars = self._synchronized_exemplars(global_model, datasets, progress, n_jobs)

        self.global_model_ = global_model
        self.exemplar_models_ = exemplars
        self.exemplar_settings_ = np.stack([parameters[rows].mean(axis=0) for rows in members])
        self.exemplar_lengths_ = np.array([lengths[rows].mean() for rows in members])
        self.rate_ = None if rate is None else float(rate)
        self.point_names_ = point_names
        self.ridge_ = self._choose_ridge()
        self._build()
        return self

    def _synchronized_exemplars(self, global_model, datasets, progress, n_jobs=None):
        """One local model per exemplar's (time-normalised) sequences, docs/design.md §1.2."""
        # Step 1, per exemplar: one EM step from the global model, whose
        # E-step aligns state i of every exemplar to the same phase.
        # The exemplars are independent and EM is kernel time (the kernels
        # release the GIL), so n_jobs threads train them at once.
        starts = [(global_model, data) for data in datasets]
        exemplars = map_chunks(
            Each(ParametricHMM._start_exemplar), starts, shared=self, n_jobs=n_jobs, chunk_size=1
        )
        # The shrinkage target is the within-exemplar covariance pooled over
        # exemplars (weighted by their sequence counts): the global model's
        # covariances also hold the spread *between* settings, which would
        # blur exactly what recognition measures.
        counts = np.array([len(data) for data in datasets], dtype=float)
        pooled = weighted_sum(counts / counts.sum(), np.stack([m.covars_ for m in exemplars]))
        # Step 2: means frozen, covariances (shrunk) and durations re-estimated.
        jobs = [(local, data, pooled) for local, data in zip(exemplars, datasets, strict=True)]
        return map_chunks(
            Each(ParametricHMM._refine_exemplar), jobs, shared=self, n_jobs=n_jobs, chunk_size=1,
            progress=progress, description="exemplar models",
        )  # fmt: skip

    def _start_exemplar(self, job):
        global_model, data = job
        local = self._hmm()
        local.fit_from(data, init=global_model, n_iter=1)
        return local

    def _refine_exemplar(self, job):
        local, data, pooled = job
        alpha = self.covariance_shrinkage
        local.covars_ = (1 - alpha) * local.covars_ + alpha * pooled
        if self.local_iter > 0:
            local.fit_from(
                data,
                init=local,
                fixed=("means",),
                n_iter=self.local_iter,
                shrinkage=(pooled, alpha),
            )
        local.duration_probs_ = floor_duration_probs(
            local.duration_probs_, self.duration_floor, *local._bounds()
        )
        return local

    def _build(self):
        """Stack exemplar parameters and build the layout from ``ridge_`` (after fit or load)."""
        self._means = np.stack([m.means_ for m in self.exemplar_models_])
        self._covars = np.stack([m.covars_ for m in self.exemplar_models_])
        self._duration_probs = np.stack([m.duration_probs_ for m in self.exemplar_models_])
        self._duration_support = self._duration_probs > 0
        self._log_duration_probs = np.log(np.where(self._duration_support, self._duration_probs, 1))
        self.layout_ = make_layout(
            self.exemplar_settings_,
            self.layout,
            extrapolation=self.extrapolation,
            ridge=self.ridge_,
        )
        self._corner_layout = None
        self._roots = None
        self._estimation_cache = {}
        self._prefix_scale = None  # (mean exemplar length, longest movement) of prefix_length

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
        return X if self.n_samples is None else resample(X, self.n_samples)

    def _normalise_all(self, sequences):
        return [self._normalise(X) for X in sequences]

    def _check_fitted(self):
        if self.global_model_ is None:
            raise ValueError(
                "this ParametricHMM is not trained yet: call fit(sequences, parameters)."
            )

    # ---------------------------------------------------------- interpolation

    @property
    def n_dims(self) -> int:
        """Dimension of a frame (stacked point coordinates)."""
        self._check_fitted()
        return self.global_model_.n_dims

    @property
    def n_parameters(self) -> int:
        """Dimension d of the setting space."""
        self._check_fitted()
        return self.exemplar_settings_.shape[1]

    def _layout(self, layout="full"):
        """The exemplar layout: ``"full"`` or ``"corners"`` (outermost exemplars only)."""
        self._check_fitted()
        if layout == "full":
            return self.layout_
        if layout == "corners":
            if self._corner_layout is None:
                self._corner_layout = self.layout_.corners()
            return self._corner_layout
        raise ValueError(f"layout must be 'full' or 'corners', got {layout!r}.")

    def interpolation(self, p, *, clip: bool = False, layout: str = "full"):
        """Exemplar indices, weights and their Jacobian at setting p.

        Returns
        -------
        Interpolation
            ``indices`` (m,), ``weights`` (m,), ``jacobian`` (m, d) = d weights / d p,
            ``setting`` (d,); :meth:`blend` turns the first two into a model.
        """
        return self._layout(layout).interpolate(p, clip=clip)

    def blend(self, indices, weights) -> LeftRightHMM:
        """The LeftRightHMM blending the given exemplars with the given weights.

        Means and covariances blend linearly (:func:`blend_covariances` keeps a
        covariance positive definite under negative weights), durations in
        the log domain (:func:`blend_duration_probs`).

        Parameters
        ----------
        indices : int array of shape (m,)
            Exemplars, as in :attr:`exemplar_models_`.
        weights : array of shape (m,)
            Summing to one (negative when extrapolating).
        """
        self._check_fitted()
        model = self._hmm()
        model.means_ = blend_means(self._means, indices, weights)
        model.covars_ = blend_covariances(
            self._covars, indices, weights, self.covariance_type, self.min_covar
        )
        model.duration_probs_ = blend_duration_probs(self._duration_probs, indices, weights)
        return model

    def time_normalise(self, X, *, complete: bool = True) -> np.ndarray:
        """Validate a sequence and time-normalise it like the training sequences.

        A complete movement is resampled to ``n_samples`` frames. The start
        of one (``complete=False``) is resampled by the same factor as a
        movement of the exemplars' mean original length would be, so its
        frames keep their place in the normalised time; X must then be at
        the training frame rate.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        complete : bool

        Returns
        -------
        array of shape (n_samples, n_dims), or fewer frames for a prefix
        """
        X = check_frames(X, n_dims=self.n_dims)
        if self.n_samples is None:
            return X
        return resample(X, self.n_samples if complete else self.prefix_length(len(X)))

    def prefix_length(self, n_frames: int) -> int:
        """Frames of the time-normalised start of a movement of ``n_frames`` frames.

        The start is resampled by the same factor as a movement of the
        exemplars' mean original length (:meth:`time_normalise`).
        """
        self._check_fitted()
        if self.n_samples is None:
            return int(n_frames)
        if self._prefix_scale is None:
            mean_length = float(np.mean(self.exemplar_lengths_))
            self._prefix_scale = mean_length, int(self.global_model_.length_range[1])
        mean_length, longest = self._prefix_scale
        return min(max(round(n_frames * self.n_samples / mean_length), 2), longest)

    def model_at(self, p, *, clip: bool = False, layout: str = "full") -> LeftRightHMM:
        """The LeftRightHMM interpolated at setting p (docs/design.md §1.3).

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
