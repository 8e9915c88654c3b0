"""The exemplar model of a ParametricHMM: hyperparameters, training, interpolation.

:class:`ExemplarModel` trains the global and synchronized exemplar models
(docs/design.md §1.2, :mod:`.training`), stacks them into an
:class:`~.exemplars.ExemplarStack` with their layout, and blends them at any
setting (§1.3). :class:`~parametric_hmm.ParametricHMM` adds what is done with
the blend, estimation and synthesis, through the public methods here and the
stack (:meth:`ExemplarModel._fitted_stack`), the one piece of fitted state
they read.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._aliases import renamed_keyword
from .._validation import check_frames
from ..base import ParamsMixin
from ..exceptions import NotFittedError
from ..hmm.model import LeftRightHMM
from ..layouts.choice import make_layout
from ..layouts.linear import loo_ridge
from ..preprocessing.resampling import resample
from .exemplars import ExemplarStack
from .hyperparameters import (
    check_exemplars_keyword,
    check_hyperparameters,
    check_ridge,
    check_settings,
)
from .training import ExemplarTraining, train_exemplars, training_data

__all__ = ["ExemplarModel"]


class ExemplarModel(ParamsMixin):
    """Exemplar models of one movement type over a continuous setting, and their blend.

    The constructor arguments and fitted attributes are documented on
    :class:`~parametric_hmm.ParametricHMM`, the public class.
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
        n_jobs: int | None = None,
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
        self.n_jobs = n_jobs

    # -------------------------------------------------------------- training

    def base_model(self) -> LeftRightHMM:
        """An unfitted LeftRightHMM with this model's state and duration hyperparameters."""
        return LeftRightHMM(
            n_states=self.n_states,
            min_duration=self.min_duration,
            max_duration=self.max_duration,
            covariance_type=self.covariance_type,
            min_covar=self.min_covar,
            n_iter=self.n_iter,
            tol=self.tol,
        )

    @renamed_keyword("parameters", "settings")
    def fit(
        self,
        sequences,
        settings=None,
        *,
        groups=None,
        rate=None,
        progress: bool = False,
        n_jobs: int | None = None,
    ) -> ExemplarModel:
        """Train the global and the synchronized exemplar models.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims), or a MovementSet
            A MovementSet supplies its settings, rate and point names.
        settings : array of shape (K, d), d in 1..3
            The setting of every sequence (``parameters=`` is its deprecated name).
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
            Overrides the constructor's ``n_jobs`` for this call.

        Returns
        -------
        self
        """
        check_hyperparameters(self)
        n_jobs = self.n_jobs if n_jobs is None else n_jobs
        data = training_data(sequences, settings, groups, rate, self.setting_tol)
        normalised = self._normalise_all(data.sequences)
        global_model = self.base_model()
        global_model.fit(normalised, n_jobs=n_jobs)
        datasets = [[normalised[k] for k in rows] for rows in data.members]
        training = ExemplarTraining(
            self.base_model(), self.covariance_shrinkage, self.local_iter, self.duration_floor
        )
        exemplars = train_exemplars(
            training, global_model, datasets, n_jobs=n_jobs, progress=progress
        )
        exemplar_settings = np.stack([data.settings[rows].mean(axis=0) for rows in data.members])
        ridge = check_ridge(self.ridge)
        if ridge == "loo":
            ridge = loo_ridge(exemplar_settings, np.stack([m.means_ for m in exemplars]))
        return self._set_exemplars(
            global_model,
            exemplars,
            exemplar_settings,
            np.array([data.lengths[rows].mean() for rows in data.members]),
            rate=data.rate,
            point_names=data.point_names,
            ridge=ridge,
        )

    @classmethod
    def from_exemplars(
        cls,
        global_model,
        exemplar_models,
        exemplar_settings,
        exemplar_lengths,
        *,
        rate=None,
        point_names=None,
        fitted_ridge=None,
        **hyperparameters,
    ) -> ExemplarModel:
        """A fitted model from trained exemplar models (what model files store).

        Parameters
        ----------
        global_model : LeftRightHMM
        exemplar_models : list of LeftRightHMM
            One per exemplar, with this model's state and duration bounds.
        exemplar_settings : array of shape (n_exemplars, d)
        exemplar_lengths : array of shape (n_exemplars,)
            Mean original length of each exemplar's sequences, frames.
        rate : float, optional
            Training frame rate (Hz).
        point_names : list of str, optional
        fitted_ridge : float, optional
            The linear layout's fitted slope penalty (``ridge_``); by default
            the ``ridge`` hyperparameter, which must then be a number.
        **hyperparameters
            Constructor arguments.
        """
        model = cls(**hyperparameters)
        check_hyperparameters(model)
        ridge = check_ridge(model.ridge) if fitted_ridge is None else fitted_ridge
        if ridge == "loo":
            raise ValueError("ridge='loo' needs the value it chose: pass fitted_ridge=<value>.")
        settings = check_settings(exemplar_settings, len(exemplar_models))
        lengths = np.asarray(exemplar_lengths, dtype=float)
        if lengths.shape != (len(exemplar_models),) or not np.all(lengths > 0):
            raise ValueError(
                f"exemplar_lengths must be {len(exemplar_models)} positive frame counts, "
                f"got {exemplar_lengths!r}."
            )
        return model._set_exemplars(
            global_model,
            list(exemplar_models),
            settings,
            lengths,
            rate=None if rate is None else float(rate),
            point_names=None if point_names is None else list(point_names),
            ridge=float(ridge),
        )

    def _set_exemplars(
        self, global_model, exemplars, settings, lengths, *, rate, point_names, ridge
    ):
        """Set the fitted attributes and build the exemplar stack (fit and from_exemplars)."""
        self.global_model_ = global_model
        self.exemplar_models_ = exemplars
        self.exemplar_settings_ = settings
        self.exemplar_lengths_ = lengths
        self.rate_ = rate
        self.point_names_ = point_names
        self.ridge_ = ridge
        self.layout_ = make_layout(
            settings, self.layout, extrapolation=self.extrapolation, ridge=ridge
        )
        self._stack = ExemplarStack(
            exemplars, self.layout_, covariance_type=self.covariance_type, min_covar=self.min_covar
        )
        self._prefix_scale = (float(np.mean(lengths)), int(global_model.length_range[1]))
        return self

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "_stack")

    def _fitted_stack(self) -> ExemplarStack:
        if not hasattr(self, "_stack"):
            raise NotFittedError(
                "this ParametricHMM is not trained yet: call fit(sequences, settings)."
            )
        return self._stack

    def _normalise_all(self, sequences):
        if self.n_samples is None:
            return list(sequences)
        return [resample(X, self.n_samples) for X in sequences]

    # ---------------------------------------------------------- interpolation

    @property
    def n_dims(self) -> int:
        """Dimension of a frame (stacked point coordinates)."""
        return self._fitted_stack().n_dims

    @property
    def n_setting_dims(self) -> int:
        """Dimension d of the setting space."""
        self._fitted_stack()
        return self.exemplar_settings_.shape[1]

    @property
    def n_parameters(self) -> int:
        """Deprecated name of :attr:`n_setting_dims`."""
        warnings.warn(
            "n_parameters is deprecated: use n_setting_dims (the setting's dimension).",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.n_setting_dims

    def interpolation(self, p, *, clip: bool = False, exemplars: str = "all", layout=None):
        """Exemplar indices, weights and their Jacobian at setting p.

        Parameters
        ----------
        p : array of shape (d,)
        clip : bool
            Outside the allowed extrapolation, use the nearest allowed setting.
        exemplars : {"all", "corners"}
            Blend every exemplar's model, or the layout's outermost ones only.
        layout : {"full", "corners"}, optional
            Deprecated name of ``exemplars`` (``"full"`` is ``"all"``).

        Returns
        -------
        Interpolation
            ``indices`` (m,), ``weights`` (m,), ``jacobian`` (m, d) = d weights / d p,
            ``setting`` (d,); :meth:`blend` turns the first two into a model.
        """
        exemplars = check_exemplars_keyword(exemplars, layout)
        return self._fitted_stack().exemplar_set(exemplars).interpolate(p, clip=clip)

    def blend(self, indices, weights) -> LeftRightHMM:
        """The LeftRightHMM blending the given exemplars with the given weights.

        Parameters
        ----------
        indices : int array of shape (m,)
            Exemplars, as in :attr:`exemplar_models_`.
        weights : array of shape (m,)
            Summing to one (negative when extrapolating).
        """
        blended = self._fitted_stack().blend(indices, weights)
        model = self.base_model()
        model.means_, model.covars_, model.duration_probs_ = blended
        return model

    def model_at(self, p, *, clip: bool = False, exemplars: str = "all", layout=None):
        """The LeftRightHMM interpolated at setting p (docs/design.md §1.3).

        Parameters
        ----------
        p : array of shape (d,)
            Setting in the units of the training settings.
        clip, exemplars, layout
            As for :meth:`interpolation`.

        Raises
        ------
        OutOfRangeError
            If p lies outside the allowed range and ``clip`` is False.
        """
        weights = self.interpolation(p, clip=clip, exemplars=exemplars, layout=layout)
        return self.blend(weights.indices, weights.weights)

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

        Parameters
        ----------
        n_frames : int
            Frames of the start as recorded.

        Returns
        -------
        int
        """
        self._fitted_stack()
        if self.n_samples is None:
            return int(n_frames)
        mean_length, longest = self._prefix_scale
        return min(max(round(n_frames * self.n_samples / mean_length), 2), longest)
