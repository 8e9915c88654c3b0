"""Classification over movement types with the setting of each (docs/design.md §1.5).

:class:`MovementRecognizer` holds one model per movement type. For a
:class:`~parametric_hmm.ParametricHMM` it maximises the likelihood over the
setting (:meth:`ParametricHMM.estimate`); a plain
:class:`~parametric_hmm.LeftRightHMM` scores the movement as it is. The type
with the highest maximised likelihood (times its prior) wins, unless its
per-frame log-likelihood falls below a rejection threshold.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .._validation import check_frames, check_sequences
from ..base import ParamsMixin, fresh_copy
from ..exceptions import NotFittedError
from ..execution.local import Each, is_path, map_chunks
from ..hmm.model import LeftRightHMM
from ..parametric.model import ParametricHMM
from ..search.setting_search import SEARCHES
from .result import Recognition, is_fitted, posterior_probabilities

__all__ = ["MovementRecognizer", "Recognition"]


PRUNE_MARGIN = 750.0
"""Nats below the best type's maximum beyond which a type's bound lets it be pruned:
``exp(-745.2)`` is the smallest positive double, so its posterior is exactly 0."""


class MovementRecognizer(ParamsMixin):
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
    ):
        self.models = models
        self.priors = priors
        self.reject_below = reject_below
        self.observation_noise = observation_noise
        self.search = search
        self.prune = prune
        self.n_jobs = n_jobs

    # ---------------------------------------------------------------- set-up

    def _check_configuration(self):
        """Validate the hyperparameters; returns the normalised priors."""
        models = self.models
        if not isinstance(models, Mapping) or not models:
            raise TypeError("models must be a non-empty dict of label -> model.")
        for label, model in models.items():
            if not isinstance(model, (ParametricHMM, LeftRightHMM)):
                raise TypeError(
                    f"model {label!r} is a {type(model).__name__}; expected a ParametricHMM "
                    "or a LeftRightHMM."
                )
        priors = self.priors
        if priors is None:
            priors = dict.fromkeys(models, 1.0)
        if set(priors) != set(models) or any(not value > 0 for value in priors.values()):
            raise ValueError("priors must give a positive probability for every model label.")
        if not self.observation_noise >= 0:
            raise ValueError(f"observation_noise must be >= 0, got {self.observation_noise!r}.")
        if not isinstance(self.prune, (bool, np.bool_)):
            raise TypeError(f"prune must be True or False, got {self.prune!r}.")
        if self.search not in SEARCHES:
            raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {self.search!r}.")
        total = sum(priors.values())
        return {label: priors[label] / total for label in models}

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
        """Dimension of a frame."""
        return next(iter(self._fitted_models().values())).n_dims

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

        Returns
        -------
        self
        """
        self._check_configuration()
        if hasattr(sequences, "sequences") and hasattr(sequences, "settings"):
            labels = sequences.labels if labels is None else labels
            parameters = sequences.settings if parameters is None else parameters
            sequences = sequences.sequences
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
        vars(self).pop("reject_below_", None)  # learned for the old models
        return self

    # ------------------------------------------------------------ inference

    @staticmethod
    def _model_input(model, X, complete, normalised):
        """X as ``model`` scores it: time-normalised for a ParametricHMM, once per length.

        ``normalised`` (length -> array) is shared by the types of one call.
        """
        if not isinstance(model, ParametricHMM) or model.n_samples is None:
            return X
        length = model.n_samples if complete else model.prefix_length(len(X))
        if length not in normalised:
            normalised[length] = model.time_normalise(X, complete=complete)
        return normalised[length]

    def _fit_one(self, model, X, complete, start=None, max_evaluations=None):
        """(maximised log-likelihood, setting or None, frames it was computed on, next setting).

        X is the model's input (:meth:`_model_input`). The next setting is
        where a search cut short by ``max_evaluations`` would have gone on
        (``None`` otherwise).
        """
        noise = self.observation_noise
        if isinstance(model, ParametricHMM):
            estimate = model.estimate(
                X,
                start=start,
                search=self.search,
                observation_noise=noise,
                complete=complete,
                max_evaluations=max_evaluations,
                time_normalised=model.n_samples is not None,
            )
            return estimate.log_likelihood, estimate.setting, len(X), estimate.next_setting
        noisy = model.with_observation_noise(noise)
        value = noisy.score(X) if complete else noisy.score_prefix(X)
        return value, None, len(X), None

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

        Parameters are those of :meth:`recognize`.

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
        X = check_frames(X, n_dims=self.n_dims)
        log_likelihoods, parameters, per_frame, next_settings = {}, {}, {}, {}
        starts = starts or {}
        normalised = {}
        inputs = {k: self._model_input(m, X, complete, normalised) for k, m in models.items()}
        log_priors = {label: float(np.log(priors[label])) for label in models}
        bounds = self._joint_bounds(models, inputs, complete, log_priors, max_evaluations)
        best_joint = -np.inf
        for label in sorted(models, key=lambda k: -bounds[k]):  # likeliest winners first
            budget = max_evaluations
            if bounds[label] < best_joint - PRUNE_MARGIN:
                budget = 1  # cannot win: evaluated at its search's start only
            value, parameter, n_frames, next_setting = self._fit_one(
                models[label], inputs[label], complete, starts.get(label), budget
            )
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

    def _joint_bounds(self, models, inputs, complete, log_priors, max_evaluations):
        """label -> upper bound on its maximised log-likelihood plus log prior (inf: none).

        Only for full searches with ``prune`` among two types or more: a budgeted
        search (a stream's provisional estimate) is cheaper than the bound, and a
        lone type has nothing to lose to.
        """
        bounds = dict.fromkeys(models, np.inf)
        if not self.prune or max_evaluations is not None or len(models) < 2:
            return bounds
        for label, model in models.items():
            if isinstance(model, ParametricHMM):
                bound = model.log_likelihood_bound(
                    inputs[label],
                    observation_noise=self.observation_noise,
                    complete=complete,
                    time_normalised=model.n_samples is not None,
                )
                bounds[label] = bound + log_priors[label]
        return bounds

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
            process; inside a Dask worker, serially (see docs/parallel.md).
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

        The results are identical whichever way they are computed.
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

    def predict(self, sequences) -> list:
        """The label of every movement (``None`` where rejected), in ``n_jobs`` processes."""
        return [result.label for result in self.recognize_many(sequences)]

    def predict_proba(self, sequences) -> np.ndarray:
        """Posterior probability of every type, array of shape (n_sequences, n_classes).

        Column j is the type ``classes_[j]``; each row sums to one and is
        the movement's ``Recognition.probabilities`` (Bayes with the priors;
        the priors themselves if no type can produce it), also for a
        rejected movement. :meth:`predict` gives the label of the largest
        probability unless the movement is rejected.
        """
        classes = self.classes_
        return np.array(
            [[r.probabilities[k] for k in classes] for r in self.recognize_many(sequences)],
            dtype=float,
        ).reshape(-1, len(classes))

    def score(self, sequences, labels) -> float:
        """Fraction of movements whose recognized label equals ``labels`` (accuracy)."""
        labels = list(labels)
        predicted = self.predict(sequences)
        if len(labels) != len(predicted):
            raise ValueError(f"got {len(predicted)} sequences but {len(labels)} labels.")
        return float(np.mean([p == t for p, t in zip(predicted, labels, strict=True)]))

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
        e times less likely than the worst known movements. On the simulated
        paper protocol (21-D) the worst test movement lies 13 nats per frame
        below the training 1 % quantile, a random walk or a motionless arm
        thousands. Better still, calibrate on held-out movements.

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
            X = self._model_input(models[label], check_frames(X, n_dims=self.n_dims), True, {})
            value, _, n_frames, _ = self._fit_one(models[label], X, True)
            per_frame.append(value / n_frames)
        if margin is None:
            margin = float(self.n_dims)
        self.reject_below_ = float(np.quantile(per_frame, quantile) - margin)
        return self.reject_below_
