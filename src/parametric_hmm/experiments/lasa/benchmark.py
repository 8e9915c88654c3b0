"""The two benchmarks: leave-one-out synthesis, and shape recognition against 1-NN DTW."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from parametric_hmm.datasets import resample
from parametric_hmm.evaluation import classification_rate, dtw
from parametric_hmm.execution.local import Each, map_chunks
from parametric_hmm.experiments.lasa.methods import METHODS, Method, fit_phmm
from parametric_hmm.experiments.lasa.scores import (
    _groups,
    dtw_error,
    leave_one_out,
    trajectory_rmse,
)

DTW_SAMPLES = 100
"""1-NN DTW compares demonstrations resampled to this many samples."""

RECOGNIZERS: dict[str, float] = {"phmm": 0.0, "phmm_noise_1mm": 1.0}
"""Recognition runs by ``results.json`` key: the recognizer's ``observation_noise`` in mm.

``0`` is the library default. With one demonstration per exemplar the state
covariances only hold the within-demonstration scatter, so a new
demonstration is far less likely than the training ones; 1 mm of assumed
noise (about three LASA pixels) accounts for the demo-to-demo variation.
"""


@dataclass(frozen=True)
class FoldScore:
    """Scores of one method on one held-out demonstration."""

    shape: str
    held_out: int
    method: str
    rmse: float
    dtw: float


def run_synthesis(
    movement_set,
    methods: Mapping[str, Method] | None = None,
    *,
    keep: Callable[[str, int], bool] | None = None,
    progress: bool = True,
    n_jobs: int | None = None,
    client=None,
) -> tuple[list[FoldScore], dict[tuple[str, int], dict[str, np.ndarray]]]:
    """Leave-one-out synthesis of every demonstration of every label.

    Parameters
    ----------
    movement_set : MovementSet
        Demonstrations with ``labels``, the start position as
        ``parameters`` and per-sequence ``rates`` in Hz.
    methods : mapping of str to method, default :data:`METHODS`
    keep : callable (label, held_out) -> bool, optional
        Which folds' syntheses to return (for figures); none by default.
    progress : bool, default True
        Show a tqdm progress bar.
    n_jobs : int, optional
        Worker processes for the folds (``-1``: every core).
    client : dask.distributed.Client, optional
        Run the folds as tasks on this Dask cluster instead. Either way the
        scores are those of the serial run. The methods must then be
        module-level functions (picklable).

    Returns
    -------
    scores : list of FoldScore
        One per fold and method.
    syntheses : dict
        ``{(label, held_out): {method: trajectory}}`` for the kept folds.
    """
    methods = dict(METHODS if methods is None else methods)
    folds = []
    for label, indices in _groups(movement_set).items():
        sequences = [np.asarray(movement_set.sequences[i], dtype=float) for i in indices]
        starts = np.asarray(movement_set.settings, dtype=float)[indices]
        periods = 1.0 / movement_set.rates[indices]
        for held_out, train in leave_one_out(len(indices)):
            kept = keep is not None and keep(label, held_out)
            folds.append(
                (label, held_out, [sequences[i] for i in train], starts[train], starts[held_out],
                 sequences[held_out], float(np.mean(periods[train])), kept)
            )  # fmt: skip
    outcomes = map_chunks(
        Each(_synthesis_fold), folds, shared=methods, n_jobs=n_jobs, prefer="processes",
        client=client, progress=progress, description="LASA synthesis folds",
    )  # fmt: skip
    scores = [score for fold_scores, _ in outcomes for score in fold_scores]
    syntheses = {
        (fold[0], fold[1]): outputs
        for fold, (_, outputs) in zip(folds, outcomes, strict=True)
        if outputs is not None
    }
    return scores, syntheses


def _synthesis_fold(methods, fold):
    """One held-out demonstration: every method's synthesis and scores (a task)."""
    label, held_out, train_sequences, train_starts, new_start, reference, dt, kept = fold
    scores, outputs = [], {}
    for name, method in methods.items():
        synthesis = np.asarray(method(train_sequences, train_starts, new_start, len(reference), dt))
        scores.append(FoldScore(label, held_out, name, trajectory_rmse(synthesis, reference),
                                dtw_error(synthesis, reference)))  # fmt: skip
        outputs[name] = synthesis
    return scores, outputs if kept else None


# ---------------------------------------------------------------------------
# Recognition benchmark
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ClassificationResult:
    """Leave-one-out classification of every demonstration.

    Attributes
    ----------
    labels : list of str
        True label of each demonstration.
    phmm_labels : list of str
        Label recognised by the MovementRecognizer.
    phmm_start_errors : ndarray of shape (n_sequences,)
        Distance between the estimated and the true start, data units.
    nn_dtw_labels : list of str
        Label of the 1-NN DTW neighbour among all other demonstrations.
    """

    labels: list[str]
    phmm_labels: list[str]
    phmm_start_errors: np.ndarray
    nn_dtw_labels: list[str]

    @property
    def phmm_accuracy(self) -> float:
        """Fraction of demonstrations the PHMM recognizer labels correctly."""
        return classification_rate(self.phmm_labels, self.labels)

    @property
    def nn_dtw_accuracy(self) -> float:
        """Fraction of demonstrations 1-NN DTW labels correctly."""
        return classification_rate(self.nn_dtw_labels, self.labels)


def run_classification(
    movement_set,
    *,
    observation_noise: float = 0.0,
    progress: bool = True,
    n_jobs: int | None = None,
    client=None,
) -> ClassificationResult:
    """Leave-one-out shape classification with estimated start, PHMM vs 1-NN DTW.

    For the fold of demonstration ``j`` of label ``s``, the recognizer holds
    the PHMM of every other label trained on all its demonstrations and the
    PHMM of ``s`` trained on the other ones; 1-NN DTW searches all the other
    demonstrations. Both classify the same held-out demonstration.

    Parameters
    ----------
    movement_set : MovementSet
    observation_noise : float, default 0
        Passed to :class:`~parametric_hmm.MovementRecognizer`: standard
        deviation (data units, mm) added to every model coordinate.
    progress : bool, default True
    n_jobs : int, optional
        Worker processes for the model fits and the folds (``-1``: every core).
    client : dask.distributed.Client, optional
        Run them as tasks on this Dask cluster instead (the full models are
        sent to each worker once); the result is that of the serial run.
    """
    groups = _groups(movement_set)
    sequences = [np.asarray(sequence, dtype=float) for sequence in movement_set.sequences]
    starts = np.asarray(movement_set.settings, dtype=float)
    where = dict(n_jobs=n_jobs, prefer="processes", client=client, progress=progress)
    shapes = [([sequences[i] for i in indices], starts[indices]) for indices in groups.values()]
    fitted = map_chunks(Each(_fit_shape), shapes, description="LASA models", **where)
    full = dict(zip(groups, fitted, strict=True))
    folds = [
        (label, [sequences[indices[i]] for i in train], starts[indices[train]],
         sequences[indices[held_out]], starts[indices[held_out]])
        for label, indices in groups.items()
        for held_out, train in leave_one_out(len(indices))
    ]  # fmt: skip
    order = [int(indices[held_out]) for indices in groups.values()
             for held_out, _ in leave_one_out(len(indices))]  # fmt: skip
    outcomes = map_chunks(
        Each(_classification_fold), folds, shared=(full, observation_noise),
        description="LASA recognition folds", **where,
    )  # fmt: skip
    labels = [fold[0] for fold in folds]
    phmm_labels = [label for label, _ in outcomes]
    start_errors = np.asarray([error for _, error in outcomes])
    all_labels = np.asarray(movement_set.labels)
    nearest = _nearest_neighbours_dtw(sequences)
    nn_labels = [str(all_labels[nearest[index]]) for index in order]
    return ClassificationResult(labels, phmm_labels, start_errors, nn_labels)


def _fit_shape(shared, shape):
    """The PHMM of one shape on all its demonstrations (a task)."""
    return fit_phmm(*shape)


def _classification_fold(shared, fold):
    """One held-out demonstration: (recognized label, start error) (a task)."""
    from parametric_hmm import MovementRecognizer

    full, observation_noise = shared
    label, train_sequences, train_starts, sequence, start = fold
    models = dict(full)
    models[label] = fit_phmm(train_sequences, train_starts)
    recognition = MovementRecognizer(models, observation_noise=observation_noise).recognize(
        sequence
    )
    error = float(np.linalg.norm(np.asarray(recognition.setting, dtype=float) - start))
    return str(recognition.label), error


def _nearest_neighbours_dtw(sequences: Sequence[np.ndarray]) -> np.ndarray:
    """Index of each sequence's DTW-nearest other sequence (resampled to DTW_SAMPLES)."""
    resampled = [resample(sequence, DTW_SAMPLES) for sequence in sequences]
    n = len(resampled)
    distances = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            distances[i, j] = distances[j, i] = dtw(resampled[i], resampled[j]).cost
    return np.argmin(distances, axis=1)


def _classification_summary(movement_set, progress: bool, **where) -> dict:
    """Recognition results for every entry of :data:`RECOGNIZERS`, and 1-NN DTW.

    ``where`` (``n_jobs=``, ``client=``) says where the folds run.
    """
    summary: dict = {}
    for key, noise in RECOGNIZERS.items():
        result = run_classification(
            movement_set, observation_noise=noise, progress=progress, **where
        )
        summary[key] = {
            "observation_noise": noise,
            "accuracy": result.phmm_accuracy,
            "start_error_mean": float(np.mean(result.phmm_start_errors)),
            "start_error_median": float(np.median(result.phmm_start_errors)),
            "errors": _confusions(result.labels, result.phmm_labels),
        }
    summary["nn_dtw"] = {
        "accuracy": result.nn_dtw_accuracy,
        "n_samples": DTW_SAMPLES,
        "errors": _confusions(result.labels, result.nn_dtw_labels),
    }
    summary["n_classes"] = len(set(result.labels))
    summary["n_folds"] = len(result.labels)
    return summary


def _confusions(truth: Sequence[str], predicted: Sequence[str]) -> list[list[str]]:
    """The misclassified items as [true, predicted] pairs."""
    return [[a, b] for a, b in zip(truth, predicted, strict=True) if a != b]
