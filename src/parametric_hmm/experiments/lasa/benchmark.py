"""The two benchmarks: leave-one-out synthesis, and shape recognition against 1-NN DTW."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from parametric_hmm.datasets import resample
from parametric_hmm.evaluation import classification_rate, dtw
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

    Returns
    -------
    scores : list of FoldScore
        One per fold and method.
    syntheses : dict
        ``{(label, held_out): {method: trajectory}}`` for the kept folds.
    """
    from tqdm import tqdm

    methods = dict(METHODS if methods is None else methods)
    groups = _groups(movement_set)
    n_folds = sum(len(indices) for indices in groups.values())
    scores: list[FoldScore] = []
    syntheses: dict[tuple[str, int], dict[str, np.ndarray]] = {}
    with tqdm(total=n_folds, desc="LASA synthesis", unit="fold", disable=not progress) as bar:
        for label, indices in groups.items():
            sequences = [np.asarray(movement_set.sequences[i], dtype=float) for i in indices]
            starts = np.asarray(movement_set.parameters, dtype=float)[indices]
            periods = 1.0 / movement_set.rates[indices]
            for held_out, train in leave_one_out(len(indices)):
                reference = sequences[held_out]
                train_sequences = [sequences[i] for i in train]
                outputs = {}
                for name, method in methods.items():
                    synthesis = np.asarray(
                        method(
                            train_sequences,
                            starts[train],
                            starts[held_out],
                            len(reference),
                            float(np.mean(periods[train])),
                        )
                    )
                    scores.append(
                        FoldScore(
                            label,
                            held_out,
                            name,
                            trajectory_rmse(synthesis, reference),
                            dtw_error(synthesis, reference),
                        )
                    )
                    outputs[name] = synthesis
                if keep is not None and keep(label, held_out):
                    syntheses[(label, held_out)] = outputs
                bar.update()
    return scores, syntheses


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
    movement_set, *, observation_noise: float = 0.0, progress: bool = True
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
    """
    from tqdm import tqdm

    from parametric_hmm import MovementRecognizer

    groups = _groups(movement_set)
    sequences = [np.asarray(sequence, dtype=float) for sequence in movement_set.sequences]
    starts = np.asarray(movement_set.parameters, dtype=float)
    n_folds = sum(len(indices) for indices in groups.values())
    labels, phmm_labels, start_errors = [], [], []
    with tqdm(
        total=len(groups) + n_folds, desc="LASA recognition", unit="model", disable=not progress
    ) as bar:
        full = {}
        for label, indices in groups.items():
            full[label] = fit_phmm([sequences[i] for i in indices], starts[indices])
            bar.update()
        order = []
        for label, indices in groups.items():
            for held_out, train in leave_one_out(len(indices)):
                index = int(indices[held_out])
                models = dict(full)
                models[label] = fit_phmm(
                    [sequences[indices[i]] for i in train], starts[indices[train]]
                )
                recognizer = MovementRecognizer(models, observation_noise=observation_noise)
                recognition = recognizer.recognize(sequences[index])
                labels.append(label)
                phmm_labels.append(str(recognition.label))
                start_errors.append(
                    float(
                        np.linalg.norm(
                            np.asarray(recognition.parameter, dtype=float) - starts[index]
                        )
                    )
                )
                order.append(index)
                bar.update()
    all_labels = np.asarray(movement_set.labels)
    nearest = _nearest_neighbours_dtw(sequences)
    nn_labels = [str(all_labels[nearest[index]]) for index in order]
    return ClassificationResult(labels, phmm_labels, np.asarray(start_errors), nn_labels)


def _nearest_neighbours_dtw(sequences: Sequence[np.ndarray]) -> np.ndarray:
    """Index of each sequence's DTW-nearest other sequence (resampled to DTW_SAMPLES)."""
    resampled = [resample(sequence, DTW_SAMPLES) for sequence in sequences]
    n = len(resampled)
    distances = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            distances[i, j] = distances[j, i] = dtw(resampled[i], resampled[j]).cost
    return np.argmin(distances, axis=1)


def _classification_summary(movement_set, progress: bool) -> dict:
    """Recognition results for every entry of :data:`RECOGNIZERS`, and 1-NN DTW."""
    summary: dict = {}
    for key, noise in RECOGNIZERS.items():
        result = run_classification(movement_set, observation_noise=noise, progress=progress)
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
