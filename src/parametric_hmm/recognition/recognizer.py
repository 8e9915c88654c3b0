"""Classification over movement types with the setting of each (docs/design.md §1.5).

:class:`MovementRecognizer` holds one model per movement type. For a
:class:`~parametric_hmm.ParametricHMM` it maximises the likelihood over the
setting (:meth:`ParametricHMM.estimate`); a plain
:class:`~parametric_hmm.LeftRightHMM` scores the movement as it is. The type
with the highest maximised likelihood (times its prior) wins, unless its
per-frame log-likelihood falls below a rejection threshold.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import numpy as np

from .._validation import check_frames, check_sequences
from ..base import ParamsMixin, fresh_copy
from ..exceptions import NotFittedError
from ..execution.local import Each, is_path, map_chunks
from ..features import MIN_ADAPT_MOVEMENTS, FeaturePipeline
from ..parametric.model import ParametricHMM
from .classifier import ClassifierMixin
from .hyperparameters import check_configuration
from .result import Recognition, is_fitted, posterior_probabilities
from .type_scores import fit_type, joint_bounds, model_input

__all__ = ["MovementRecognizer", "Recognition"]


PRUNE_MARGIN = 750.0
"""Nats below the best type's maximum beyond which a type's bound lets it be pruned:
``exp(-745.2)`` is the smallest positive double, so its posterior is exactly 0."""


class MovementRecognizer(ClassifierMixin, ParamsMixin):
    """Classify movements among several types and estimate their settings.

    Give it fitted models and call :meth:`recognize`, or give it unfitted
    ones and :meth:`fit` it on labelled movements (a scikit-learn
    classifier: ``fit``/``predict``/``predict_proba``/``score``, ``clone``
    and grid search work). scikit-learn's ``clone`` copies the models
    unfitted, as for any estimator: a clone of a recognizer built from
    fitted models must be :meth:`fit` before it recognizes.

    Parameters
    ----------
    models : dict of str -> ParametricHMM or LeftRightHMM
        One model per movement type. Plain LeftRightHMMs score the
        sequence as given (it must have a feasible length); ParametricHMMs
        time-normalise it and estimate the setting.
    priors : dict of str -> float, optional
        Prior probability of each type (default uniform); normalised.
    reject_below : float, optional
        Reject a movement (``label=None``) whose best log-likelihood per
        frame of the time-normalised sequence is below this value. A
        threshold learned by :meth:`calibrate_rejection` (``reject_below_``)
        takes its place.
    observation_noise : float
        Tracker noise standard deviation assumed on every coordinate (data units).
    search : {"gauss-newton", "hierarchical", "best-exemplar"}
        The setting search, passed to :meth:`ParametricHMM.estimate`.
    prune : bool
        Skip the setting search of a type that provably cannot win: the
        types are searched in the order of an upper bound on their
        likelihood (:meth:`ParametricHMM.log_likelihood_bound`), and a type
        whose bound lies more than ``PRUNE_MARGIN`` (750) nats below the
        best maximum found is evaluated only at its search's start. Its
        posterior probability is exactly 0 either way (``exp(-745)`` is the
        smallest double), so the label, the winner's setting and every
        probability are those of a full search; that type's
        ``log_likelihoods`` and ``parameters`` entry is the start, below its
        maximum. ``False`` maximises every type.
    n_jobs : int, optional
        Worker processes for :meth:`recognize_many` and so :meth:`predict`,
        :meth:`predict_proba` and :meth:`score` (``-1``: every core; ``None``: one).
    features : FeaturePipeline, optional
        The models score these features of the raw frames that :meth:`fit`,
        :meth:`recognize` and the streaming recognizer take. :meth:`fit` (on
        a MovementSet) fits a copy, ``features_``, each training person's
        states on their own movements; :meth:`adapt` fits a new person's.

    Attributes
    ----------
    classes_ : array of str, shape (n_classes,)
        The labels in the order of ``models``: the columns of
        :meth:`predict_proba`. Available once the models in use are fitted.
    models_ : dict of str -> model
        The fitted copies of ``models``; only after :meth:`fit` (a recognizer
        given fitted models uses ``models`` themselves).
    reject_below_ : float
        The threshold learned by :meth:`calibrate_rejection`; only after it.
    features_ : FeaturePipeline
        The fitted copy of ``features``; only after :meth:`fit` with features.
    """

    _estimator_type = "classifier"

    def __init__(
        self,
        models: Mapping,
        *,
        priors: Mapping | None = None,
        reject_below: float | None = None,
        observation_noise: float = 0.0,
        search: str = "gauss-newton",
        prune: bool = True,
        n_jobs: int | None = None,
        features: FeaturePipeline | None = None,
    ):
        self.models = models
        self.priors = priors
        self.reject_below = reject_below
        self.observation_noise = observation_noise
        self.search = search
        self.prune = prune
        self.n_jobs = n_jobs
        self.features = features

    # ---------------------------------------------------------------- set-up

    def _check_configuration(self):
        """Validate the hyperparameters; returns the normalised priors."""
        return check_configuration(
            self.models, self.priors, self.observation_noise, self.prune, self.features, self.search
        )

    def _fitted_models(self):
        """The models in use (``models_`` after fit, else ``models``), checked to be fitted."""
        self._check_configuration()
        models = vars(self).get("models_", self.models)
        unfitted = [label for label, model in models.items() if not is_fitted(model)]
        if unfitted:
            raise NotFittedError(
                f"this MovementRecognizer is not trained yet: call fit(sequences, labels"
                f"[, parameters]) or give it fitted models (not fitted: {unfitted})."
            )
        dims = {label: model.n_dims for label, model in models.items()}
        if len(set(dims.values())) != 1:
            raise ValueError(f"all models must have the same frame dimension, got {dims}.")
        return models

    def __sklearn_is_fitted__(self) -> bool:
        """Whether the models in use are fitted (scikit-learn's ``check_is_fitted``)."""
        models = vars(self).get("models_", self.models)
        return isinstance(models, Mapping) and all(is_fitted(m) for m in models.values())

    @property
    def classes_(self) -> np.ndarray:
        """The labels in the models' order (the columns of :meth:`predict_proba`)."""
        return np.array(list(self._fitted_models()), dtype=object)

    @property
    def n_dims(self) -> int:
        """Dimension of a raw frame (the feature pipeline's input, if there is one)."""
        features = self._features()
        if features is not None:
            return features.n_inputs
        return next(iter(self._fitted_models().values())).n_dims

    def _features(self):
        """The feature pipeline in use (``features_`` after fit, else ``features``), or None."""
        return vars(self).get("features_", self.features)

    def _as_features(self, X):
        """One raw movement checked and, with a feature pipeline, turned into its features."""
        X = check_frames(X, n_dims=self.n_dims)
        features = self._features()
        return X if features is None else features.transform(X)

    def adapt(self, sequences) -> MovementRecognizer:
        """A copy adapted to one person from their unlabelled movements.

        Everything a recognizer learns from a new person goes through here:
        the per-person states of the feature pipeline (e.g.
        :class:`~parametric_hmm.features.PersonStandardise` over the
        person's frames) are fitted on ``sequences``. The models and ``self``
        are unchanged (the copy shares the models).

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims)
            Raw movements of the person, at least 2 (no labels).

        Returns
        -------
        MovementRecognizer
            Without a feature pipeline that reads the person, an unchanged
            copy (the movements are still checked).

        Raises
        ------
        ValueError
            Fewer than 2 movements, a movement of the wrong width, or a
            feature constant over the person's frames.
        """
        self._fitted_models()
        features = self._features()
        adapted = copy.copy(self)
        if features is None:
            if len(list(sequences)) < MIN_ADAPT_MOVEMENTS:
                raise ValueError(
                    f"adapt needs at least {MIN_ADAPT_MOVEMENTS} movements of the person"
                )
            check_sequences(sequences, n_dims=self.n_dims, name="movement")
            return adapted
        adapted.features_ = features.adapt(sequences)
        return adapted

    @property
    def threshold(self) -> float | None:
        """The rejection threshold in use: ``reject_below_`` if learned, else ``reject_below``."""
        return vars(self).get("reject_below_", self.reject_below)

    def fit(self, sequences, labels, parameters=None, *, progress: bool = False):
        """Fit a copy of every type's model on the movements of that type.

        Parameters
        ----------
        sequences : list of arrays of shape (n_frames_k, n_dims), or a MovementSet
            A MovementSet supplies labels and parameters when those are None.
        labels : sequence of str, length K
        parameters : array of shape (K, d), optional
            Settings; needed when a model is a ParametricHMM.
        progress : bool, default False
            A progress bar over the types' fits.

        Returns
        -------
        self
        """
        self._check_configuration()
        is_set = hasattr(sequences, "sequences") and hasattr(sequences, "settings")
        if self.features is not None:
            if not is_set:
                raise TypeError("a recognizer with features is fitted on a MovementSet")
            features = copy.deepcopy(self.features)
            transformed = features.fit_transform(sequences)
        if is_set:
            labels = sequences.labels if labels is None else labels
            parameters = sequences.settings if parameters is None else parameters
            sequences = sequences.sequences
        if self.features is not None:
            sequences = transformed
        sequences = check_sequences(sequences)
        labels = np.asarray(list(labels), dtype=object)
        if len(labels) != len(sequences):
            raise ValueError(f"got {len(sequences)} sequences but {len(labels)} labels.")
        fitted = {}
        for label, template in self.models.items():
            rows = np.flatnonzero(labels == label)
            if rows.size == 0:
                raise ValueError(f"no training movement has the label {label!r}.")
            model = fresh_copy(template)
            chosen = [sequences[k] for k in rows]
            if isinstance(model, ParametricHMM):
                if parameters is None:
                    raise TypeError(
                        f"model {label!r} is a ParametricHMM: fit needs the setting of every "
                        "sequence, fit(sequences, labels, parameters)."
                    )
                model.fit(chosen, np.asarray(parameters)[rows], progress=progress)
            else:
                model.fit(chosen)
            fitted[label] = model
        self.models_ = fitted
        if self.features is not None:
            self.features_ = features
        vars(self).pop("reject_below_", None)  # learned for the old models
        return self

    # ------------------------------------------------------------ inference

    def recognize(
        self,
        X,
        *,
        complete: bool = True,
        starts: Mapping | None = None,
        max_evaluations: int | None = None,
    ) -> Recognition:
        """Classify one movement and estimate its setting.

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
        complete : bool
            ``False``: X is an unfinished movement (its first frames); every
            type is scored by its maximised prefix likelihood.
        starts : dict of str -> array of shape (d,), optional
            Starting settings of some types' searches (a warm start, e.g.
            the previous estimate of a movement under way); the others
            search from scratch.
        max_evaluations : int, optional
            Likelihood passes allowed per type (:meth:`ParametricHMM.estimate`);
            by default each search runs to convergence.

        Returns
        -------
        Recognition
        """
        return self.recognize_resumable(
            X, complete=complete, starts=starts, max_evaluations=max_evaluations
        )[0]

    def recognize_resumable(
        self,
        X,
        *,
        complete: bool = True,
        starts: Mapping | None = None,
        max_evaluations: int | None = None,
    ) -> tuple[Recognition, dict]:
        """:meth:`recognize`, and where each type's budgeted search would go on.

        For a movement under way (``complete=False``) recognized again as
        frames arrive: pass the next call ``starts`` = the settings evaluated
        now (``Recognition.settings``) updated with the settings returned
        here, so each search resumes where this one stopped
        (:class:`~parametric_hmm.recognition.streaming.StreamingRecognizer`).

        Parameters
        ----------
        X : array of shape (n_frames, n_dims)
            The movement, or its beginning.
        complete : bool, default True
            Whether X is a whole movement (else a prefix).
        starts : dict of str to array of shape (d,), optional
            label -> the setting each type's search starts from.
        max_evaluations : int, optional
            Budget of objective evaluations per type's search.

        Returns
        -------
        recognition : Recognition
        next_settings : dict of str -> array of shape (d,)
            label -> the setting a search cut short by ``max_evaluations``
            would have tried next; a type whose search converged, or a plain
            HMM, has none.
        """
        models = self._fitted_models()
        priors = self._check_configuration()
        X = self._as_features(X)
        log_likelihoods, parameters, per_frame, next_settings = {}, {}, {}, {}
        starts = starts or {}
        normalised = {}
        inputs = {k: model_input(m, X, complete, normalised) for k, m in models.items()}
        log_priors = {label: float(np.log(priors[label])) for label in models}
        bounds = dict.fromkeys(models, np.inf)
        # A budgeted search (a stream's provisional estimate) is cheaper than the
        # bound, and a lone type has nothing to lose to.
        if self.prune and max_evaluations is None and len(models) > 1:
            bounds = joint_bounds(
                models, inputs, complete, log_priors, observation_noise=self.observation_noise
            )
        best_joint = -np.inf
        for label in sorted(models, key=lambda k: -bounds[k]):  # likeliest winners first
            budget = max_evaluations
            if bounds[label] < best_joint - PRUNE_MARGIN:
                budget = 1  # cannot win: evaluated at its search's start only
            value, parameter, n_frames, next_setting = fit_type(
                models[label], inputs[label], complete, search=self.search,
                observation_noise=self.observation_noise, start=starts.get(label),
                max_evaluations=budget,
            )  # fmt: skip
            if next_setting is not None:
                next_settings[label] = next_setting
            log_likelihoods[label] = value
            parameters[label] = parameter
            per_frame[label] = value / n_frames
            best_joint = max(best_joint, value + log_priors[label])
        labels = list(models)
        log_likelihoods = {k: log_likelihoods[k] for k in labels}  # in the models' order
        parameters = {k: parameters[k] for k in labels}
        probabilities = posterior_probabilities(log_likelihoods, log_priors)
        best = max(labels, key=probabilities.__getitem__)  # the first of equal ones
        threshold = self.threshold
        if threshold is not None and per_frame[best] < threshold:
            result = Recognition(None, None, log_likelihoods, parameters, probabilities)
        else:
            result = Recognition(best, parameters[best], log_likelihoods, parameters, probabilities)
        return result, next_settings

    def recognize_many(
        self,
        sequences,
        *,
        n_jobs: int | None = None,
        client=None,
        chunk_size: int | None = None,
        load=None,
        rate: float | None = None,
        progress: bool = False,
    ) -> list[Recognition]:
        """:meth:`recognize` for every sequence, list of Recognition in input order.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims), or of paths
            A path (str or path-like) names a file of one movement, read by
            ``load`` where it is recognized.
        n_jobs : int, optional
            Worker processes on this machine for this call (``-1``: every
            core; ``None``: the constructor's ``n_jobs``, else that of an
            enclosing ``joblib.parallel_config``). The search holds the GIL
            most of the time, so processes (joblib's loky, kept warm between
            calls; the models reach each once per worker lifetime), not
            threads. A batch too small to pay for them is recognized in this
            process; inside a Dask worker, serially (the manual's page on
            parallel and cluster runs).
        client : dask.distributed.Client, optional
            Recognize on this Dask cluster instead: the models are sent once
            per client, the sequences in chunks.
        chunk_size : int, optional
            Sequences per task (default: sized from the measured cost of one
            movement, a few tasks per worker); given, the workers are always
            used.
        load : callable ``load(path, rate) -> array``, optional
            Reads a path item, e.g. :func:`parametric_hmm.datasets.load_sequence`
            (needed only when items are paths; it must be picklable for
            processes and Dask).
        rate : float, optional
            Frame rate (Hz) of path items whose files do not state one.
        progress : bool
            A progress bar over recognized movements.

        Returns
        -------
        list of Recognition
            In input order, identical whichever way they are computed.
        """
        sequences = list(sequences)
        if load is None and any(is_path(x) for x in sequences):
            raise TypeError(
                "recognize_many got file paths but no reader: pass "
                "load=parametric_hmm.datasets.load_sequence (or your own load(path, rate))."
            )
        task = Each(MovementRecognizer.recognize, load=load, rate=rate)
        n_jobs = self.n_jobs if n_jobs is None else n_jobs
        return map_chunks(
            task, sequences, shared=self, n_jobs=n_jobs, prefer="processes", client=client,
            chunk_size=chunk_size, progress=progress, description="recognize",
        )  # fmt: skip

    def calibrate_rejection(
        self, sequences, labels, *, quantile: float = 0.01, margin: float | None = None
    ) -> float:
        """Learn the rejection threshold ``reject_below_`` from movements of known types.

        The threshold is the ``quantile`` of the per-frame log-likelihoods
        of the given movements under their own type's model, minus
        ``margin`` nats per frame. Movements at new settings and by new
        repetitions fit worse than the training movements themselves, so the
        default margin is one nat per coordinate and frame (``n_dims``): a
        movement is rejected when each of its coordinates is, frame by frame,
        e times less likely than the worst known movements; a random walk or a
        motionless arm falls far below that. Better still, calibrate on held-out
        movements.

        Parameters
        ----------
        sequences : iterable of arrays of shape (n_frames, n_dims)
            Movements of known types.
        labels : sequence of str
            Their types, each a key of ``models``.
        quantile : float, default 0.01
            Quantile of the per-frame log-likelihoods that sets the threshold.
        margin : float, optional
            Nats per frame below that quantile; default ``n_dims``.

        Returns
        -------
        float
            The threshold, also stored in ``reject_below_`` (the constructor
            argument ``reject_below`` is left alone).
        """
        models = self._fitted_models()
        labels = list(labels)
        sequences = list(sequences)
        if len(labels) != len(sequences):
            raise ValueError(f"got {len(sequences)} sequences but {len(labels)} labels.")
        unknown = set(labels) - set(models)
        if unknown:
            raise ValueError(f"labels {sorted(unknown)} have no model.")
        per_frame = []
        for X, label in zip(sequences, labels, strict=True):
            X = model_input(models[label], self._as_features(X), True, {})
            value, _, n_frames, _ = fit_type(
                models[label], X, True, search=self.search, observation_noise=self.observation_noise
            )
            per_frame.append(value / n_frames)
        if margin is None:
            margin = float(self.n_dims)
        self.reject_below_ = float(np.quantile(per_frame, quantile) - margin)
        return self.reject_below_
