"""The measuring stages: training, synthesis error, recognition, noise robustness."""

from __future__ import annotations

import time
import warnings
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np

# The paper's stages use the library's public names only.
from parametric_hmm import ConvergenceWarning, MovementRecognizer, OutOfRangeError, ParametricHMM
from parametric_hmm.evaluation import (
    average_movement,
    classification_rate,
    confusion_matrix,
    position_error,
    synthesis_error,
)
from parametric_hmm.experiments.paper.protocol import MODELS, Protocol
from parametric_hmm.experiments.paper.raster import (
    Raster,
    corner_subset,
    inner_mask,
    raster_mean,
)
from parametric_hmm.experiments.training import fit_per_type


@contextmanager
def _recorded(log: list, stage: str):
    """ConvergenceWarnings inside the block go to ``log`` as {stage, message}; others pass on."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        yield
    for item in caught:
        if issubclass(item.category, ConvergenceWarning):
            log.append({"stage": stage, "message": str(item.message)})
        else:
            warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)


def train_models(train, *, progress: bool = False, log: list | None = None):
    """Fit one ParametricHMM per type on all exemplars and, separately, on the corners.

    Parameters
    ----------
    train : MovementSet
    progress : bool
        Show a progress bar over the models.
    log : list, optional
        Receives ConvergenceWarnings as dicts (stage, message).

    Returns
    -------
    models : dict
        ``{"full": {type: ParametricHMM}, "corners": {type: ParametricHMM}}``.
    seconds : dict
        The same keys, training time of every model in seconds.
    """
    from tqdm.auto import tqdm

    log = [] if log is None else log
    subsets = {"full": train, "corners": corner_subset(train)}
    jobs = [(name, kind) for name in MODELS for kind in dict.fromkeys(train.labels)]
    models = {name: {} for name in MODELS}
    seconds = {name: {} for name in MODELS}
    for name, kind in tqdm(jobs, desc="train", unit="model", disable=not progress):
        start = time.perf_counter()
        with _recorded(log, f"train {name} {kind}"):
            models[name] |= fit_per_type(subsets[name], [kind])
        seconds[name][kind] = time.perf_counter() - start
    return models, seconds


def reference_movements(groups, *, n_states: int = 80, log=None) -> list:
    """The reference average of each group of repetitions (one group per test position).

    Parameters
    ----------
    groups : sequence of sequences of arrays of shape (n_frames_k, n_dims)
    n_states : int
        States of the averaging HMM (the paper: 80).
    log : list, optional
        Receives ConvergenceWarnings as dicts (stage, message).

    Returns
    -------
    list of ndarray of shape (n_frames, n_dims)
        :func:`~parametric_hmm.evaluation.average_movement` of each group.
    """
    log = [] if log is None else log
    references = []
    for group in groups:
        with _recorded(log, "reference average"):
            references.append(average_movement(list(group), n_states))
    return references


def synthesis_errors(model: ParametricHMM, references, settings, *, trim: float = 0.1):
    """Eq. 3 synthesis error of ``model`` at each setting against its reference, metres.

    Returns
    -------
    ndarray of shape (n_settings,)
        NaN where the setting lies outside the model's allowed range.
    """
    errors = np.full(len(settings), np.nan)
    for k, (p, reference) in enumerate(zip(settings, references, strict=True)):
        try:
            synthesized = model.synthesize(p, n_frames=len(reference))
        except OutOfRangeError:
            continue
        errors[k] = synthesis_error(synthesized, reference, trim=trim).rms
    return errors


def synthesis_cells(shape: tuple[int, int], stride: int = 1) -> np.ndarray:
    """(n, 2) int (row, column) of every ``stride``-th row and column of a raster, row-major."""
    return np.array(
        [(r, c) for r in range(0, shape[0], stride) for c in range(0, shape[1], stride)]
    )


def evaluate_synthesis(
    models, test, raster: Raster, protocol: Protocol, *, log=None, progress=False
) -> dict:
    """Synthesis error of every model at the chosen test positions, in cm.

    Returns
    -------
    dict
        ``{model set: {type: {"inner_cm", "all_cm", "map_cm"}}}``: the mean over
        the measured positions of the inner region, over all measured
        positions, and the (n_rows, n_cols) map (NaN where not measured).
    """
    from tqdm.auto import tqdm

    cells = synthesis_cells(raster.shape, protocol.synthesis_stride)
    measured = Raster(raster.xs, raster.ys, cells)
    inner = inner_mask(raster.shape)[tuple(cells.T)]
    labels = np.array(test.labels)
    synthesis = {name: {} for name in models}
    kinds = list(next(iter(models.values())))
    for kind in tqdm(kinds, desc="synthesis", unit="type", disable=not progress):
        members = [
            np.flatnonzero((labels == kind) & np.all(raster.cells == cell, axis=1))
            for cell in cells
        ]
        present = np.array([len(rows) > 0 for rows in members])
        references = reference_movements(
            [[test[k] for k in rows] for rows in members if len(rows)],
            n_states=protocol.reference_states,
            log=log,
        )
        positions = np.array([test.settings[rows].mean(axis=0) for rows in members if len(rows)])
        for name, per_type in models.items():
            errors_cm = np.full(len(cells), np.nan)
            errors_cm[present] = 100.0 * synthesis_errors(
                per_type[kind], references, positions, trim=protocol.trim
            )
            synthesis[name][kind] = {
                "inner_cm": float(np.nanmean(errors_cm[inner])),
                "all_cm": float(np.nanmean(errors_cm)),
                "map_cm": raster_mean(measured, errors_cm),
            }
    return synthesis


# ---------------------------------------------------------------------------
# Recognition
# ---------------------------------------------------------------------------


class RecognitionRun(NamedTuple):
    """Recognition of every test movement by one recognizer."""

    predicted: list
    """(K,) recognized type (None if rejected)."""
    true_type_estimates: np.ndarray
    """(K, 2) the true type's estimated setting, metres."""
    recognized_estimates: np.ndarray
    """(K, 2) the recognized type's estimated setting, metres (NaN if rejected)."""
    seconds: np.ndarray
    """(K,) recognition time per movement, seconds."""


def recognize_all(recognizer, sequences, labels, *, progress=False, desc="recognize"):
    """Recognize every sequence, keeping both types' estimates and the time taken.

    Parameters
    ----------
    recognizer : MovementRecognizer
    sequences : sequence of arrays of shape (n_frames, n_dims)
    labels : sequence of str
        The true type of every sequence.

    Returns
    -------
    RecognitionRun
    """
    from tqdm.auto import tqdm

    predicted, true_type, recognized, seconds = [], [], [], []
    pairs = list(zip(sequences, labels, strict=True))
    for X, label in tqdm(pairs, desc=desc, unit="movement", disable=not progress):
        start = time.perf_counter()
        result = recognizer.recognize(X)
        seconds.append(time.perf_counter() - start)
        predicted.append(result.label)
        true_type.append(result.settings[label])
        recognized.append(result.setting if result.label is not None else [np.nan, np.nan])
    return RecognitionRun(predicted, np.array(true_type), np.array(recognized), np.array(seconds))


def summarize_recognition(run: RecognitionRun, test, raster: Raster, kinds) -> dict:
    """Classification rate, confusion matrix and position errors (cm) of one run.

    Position errors use the true type's estimate unless named
    ``recognized_*`` (the recognized type's estimate, over the correctly
    and wrongly classified movements alike).
    """
    labels = test.labels
    truth = test.settings
    error_cm = 100.0 * position_error(run.true_type_estimates, truth)
    recognized = np.isfinite(run.recognized_estimates).all(axis=1)
    recognized_cm = np.full(len(labels), np.nan)
    recognized_cm[recognized] = 100.0 * position_error(
        run.recognized_estimates[recognized], truth[recognized]
    )
    matrix = confusion_matrix(run.predicted, labels, labels=[*kinds, None])
    inner = inner_mask(raster.shape)[tuple(raster.cells.T)]
    kind_array = np.array(labels)
    return {
        "classification_rate": classification_rate(run.predicted, labels),
        "confusion": {"labels": [str(k) for k in matrix.labels], "matrix": matrix.matrix},
        "position_error_cm": float(np.mean(error_cm)),
        "position_error_inner_cm": float(np.mean(error_cm[inner])),
        "position_error_median_cm": float(np.median(error_cm)),
        "recognized_position_error_cm": float(np.nanmean(recognized_cm)),
        "per_type": {
            kind: {
                "position_error_cm": float(np.mean(error_cm[kind_array == kind])),
                "classification_rate": classification_rate(
                    [p for p, t in zip(run.predicted, labels, strict=True) if t == kind],
                    [kind] * int(np.sum(kind_array == kind)),
                ),
                "map_cm": raster_mean(raster, error_cm, kind_array == kind),
            }
            for kind in kinds
        },
        "recognition_ms_median": 1000.0 * float(np.median(run.seconds)),
    }


def noisy_copies(sequences, sigma: float, seed: int) -> list:
    """Every sequence plus i.i.d. Gaussian noise of standard deviation sigma on every coordinate.

    Sequence k gets ``sigma * Z_k`` with ``Z_k`` standard normal from the
    stream ``(seed, k)``: the same draw at every sigma, so noise levels are
    paired and a larger sigma only scales the same perturbation.

    Parameters
    ----------
    sequences : sequence of arrays of shape (n_frames, n_dims)
    sigma : float
        Standard deviation, in the units of the data (metres).
    seed : int
    """
    if not sigma >= 0:
        raise ValueError(f"sigma must be a standard deviation >= 0, got {sigma!r}")
    return [
        np.asarray(X) + sigma * np.random.default_rng([seed, k]).standard_normal(np.shape(X))
        for k, X in enumerate(sequences)
    ]


def mcnemar_p(correct_a, correct_b) -> float:
    """Two-sided exact McNemar p-value: do two paired classifications differ in accuracy?

    Parameters
    ----------
    correct_a, correct_b : bool arrays of shape (K,)
        Whether each item was classified correctly under conditions a and b.
    """
    from scipy.stats import binomtest

    correct_a = np.asarray(correct_a, dtype=bool)
    correct_b = np.asarray(correct_b, dtype=bool)
    if correct_a.shape != correct_b.shape:
        raise ValueError(f"paired results differ in shape: {correct_a.shape} vs {correct_b.shape}")
    only_a = int(np.sum(correct_a & ~correct_b))
    only_b = int(np.sum(~correct_a & correct_b))
    if only_a + only_b == 0:
        return 1.0
    return float(binomtest(only_a, only_a + only_b, 0.5).pvalue)


def wilcoxon_p(errors_a, errors_b) -> float:
    """Two-sided Wilcoxon signed-rank p-value: do paired errors differ in location?

    Parameters
    ----------
    errors_a, errors_b : arrays of shape (K,)
        The error of each item under conditions a and b.
    """
    from scipy.stats import wilcoxon

    errors_a = np.asarray(errors_a, dtype=float)
    errors_b = np.asarray(errors_b, dtype=float)
    if errors_a.shape != errors_b.shape:
        raise ValueError(f"paired results differ in shape: {errors_a.shape} vs {errors_b.shape}")
    differences = errors_b - errors_a
    if not np.any(differences):
        return 1.0
    return float(wilcoxon(differences).pvalue)


def noise_robustness(models, test, levels, *, seed, clean: RecognitionRun, progress=False):
    """Classification rate and position error (cm) of ``models`` at each noise level (metres).

    ``clean`` is the run at sigma = 0 (reused, not repeated).
    """
    labels = test.labels
    clean_correct = np.array(clean.predicted, dtype=object) == np.array(labels, dtype=object)
    clean_error = position_error(clean.true_type_estimates, test.settings)
    rows = []
    for sigma in levels:
        if sigma == 0.0:
            run = clean
        else:
            recognizer = MovementRecognizer(models, observation_noise=sigma)
            run = recognize_all(
                recognizer,
                noisy_copies(test.sequences, sigma, seed),
                labels,
                progress=progress,
                desc=f"noise {100 * sigma:g} cm",
            )
        correct = np.array(run.predicted, dtype=object) == np.array(labels, dtype=object)
        error = position_error(run.true_type_estimates, test.settings)
        rows.append(
            {
                "sigma_cm": 100.0 * sigma,
                "classification_rate": float(np.mean(correct)),
                "position_error_cm": 100.0 * float(np.mean(error)),
                "mcnemar_p": mcnemar_p(clean_correct, correct),
                "wilcoxon_p": wilcoxon_p(clean_error, error),
            }
        )
    return rows


def _surface(model: ParametricHMM, X, truth, shape, extension=0.1):
    """Log-likelihood of X over a (n_y, n_x) grid of settings spanning the exemplars."""
    low = model.exemplar_settings_.min(axis=0)
    high = model.exemplar_settings_.max(axis=0)
    margin = extension * (high - low)
    xs = np.linspace(low[0] - margin[0], high[0] + margin[0], shape[1])
    ys = np.linspace(low[1] - margin[1], high[1] + margin[1], shape[0])
    settings = np.stack(np.meshgrid(xs, ys, indexing="xy"), axis=-1)
    return {
        "xs": xs,
        "ys": ys,
        "loglik": model.loglik_surface(X, settings),
        "estimate": model.estimate(X).setting,
        "truth": np.asarray(truth, dtype=float),
    }
