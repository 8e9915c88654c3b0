"""Training the synchronized exemplar models from a global model (docs/design.md §1.2).

For each exemplar's (time-normalised) sequences: one EM step from the global
model, whose E-step aligns state i of every exemplar to the same phase of
the movement; then covariances shrunk toward the within-exemplar pooled
covariance, ``local_iter`` further EM steps with the means frozen, and a
floor under every allowed duration.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._validation import check_sequences
from ..base import fresh_copy
from ..execution.local import Each, map_chunks
from ..hmm.model import LeftRightHMM
from ..preprocessing.settings import group_settings
from .blending import floor_duration_probs, weighted_sum
from .hyperparameters import check_settings

__all__ = ["ExemplarTraining", "TrainingData", "train_exemplars", "training_data"]


class TrainingData(NamedTuple):
    """Checked training sequences grouped into exemplars."""

    sequences: list
    """arrays of shape (n_frames_k, n_dims)"""
    settings: np.ndarray
    """(K, d): the setting of every sequence"""
    lengths: np.ndarray
    """(K,): original lengths, frames at ``rate``"""
    rate: float | None
    """mean frame rate (Hz), if known"""
    point_names: list | None
    members: list
    """index arrays: the sequences of every exemplar"""


def training_data(sequences, settings, groups, rate, setting_tol) -> TrainingData:
    """The arguments of :meth:`ParametricHMM.fit`, checked and grouped into exemplars.

    A MovementSet supplies its settings, rate and point names. With several
    rates, lengths are kept in frames at their mean rate. Without ``groups``,
    sequences whose settings agree within ``setting_tol`` form one exemplar.
    """
    point_names = None
    if hasattr(sequences, "sequences") and hasattr(sequences, "settings"):
        if settings is not None:
            raise TypeError("pass either a MovementSet or sequences and settings, not both.")
        movement_set = sequences
        sequences, settings = movement_set.sequences, movement_set.settings
        rate = getattr(movement_set, "rates", movement_set.rate) if rate is None else rate
        point_names = list(getattr(movement_set, "point_names", None) or []) or None
    if settings is None:
        raise TypeError("fit needs the setting of every sequence: fit(sequences, settings).")
    sequences = check_sequences(sequences)
    settings = check_settings(settings, len(sequences))
    lengths = np.array([len(X) for X in sequences], dtype=float)
    if rate is not None:
        rates = np.broadcast_to(np.asarray(rate, dtype=float), lengths.shape)
        if not np.all(rates > 0):
            raise ValueError(f"rate must be a positive frame rate in Hz, got {rate!r}.")
        rate = float(rates.mean())
        lengths = lengths / rates * rate
    if groups is None:
        groups = group_settings(settings, setting_tol).index
    else:
        groups = np.asarray(groups)
        if groups.shape != (len(sequences),):
            raise ValueError(f"groups must have shape ({len(sequences)},), got {groups.shape}.")
        groups = np.unique(groups, return_inverse=True)[1]
    members = [np.flatnonzero(groups == e) for e in range(int(groups.max()) + 1)]
    return TrainingData(sequences, settings, lengths, rate, point_names, members)


class ExemplarTraining(NamedTuple):
    """What training an exemplar model needs (sent once to each worker)."""

    base: LeftRightHMM
    """Unfitted model with the state and duration hyperparameters."""
    covariance_shrinkage: float
    local_iter: int
    duration_floor: float


def train_exemplars(training, global_model, datasets, *, n_jobs=None, progress=False):
    """One synchronized local model per exemplar.

    Parameters
    ----------
    training : ExemplarTraining
    global_model : LeftRightHMM
        Fitted on every sequence of the movement type.
    datasets : list of lists of arrays of shape (n_frames, n_dims)
        The time-normalised sequences of each exemplar.
    n_jobs : int, optional
        Threads for the exemplars (EM is kernel time, which releases the GIL).
    progress : bool
        A progress bar over the exemplars.

    Returns
    -------
    list of LeftRightHMM
    """
    starts = [(global_model, data) for data in datasets]
    exemplars = map_chunks(
        Each(_start_exemplar), starts, shared=training, n_jobs=n_jobs, chunk_size=1
    )
    # The shrinkage target is the within-exemplar covariance pooled over
    # exemplars (weighted by their sequence counts): the global model's
    # covariances also hold the spread *between* settings, which would
    # blur exactly what recognition measures.
    counts = np.array([len(data) for data in datasets], dtype=float)
    pooled = weighted_sum(counts / counts.sum(), np.stack([m.covars_ for m in exemplars]))
    jobs = [(local, data, pooled) for local, data in zip(exemplars, datasets, strict=True)]
    return map_chunks(
        Each(_refine_exemplar), jobs, shared=training, n_jobs=n_jobs, chunk_size=1,
        progress=progress, description="exemplar models",
    )  # fmt: skip


def _start_exemplar(training, job):
    """The synchronizing EM step from the global model."""
    global_model, data = job
    local = fresh_copy(training.base)
    local.fit_from(data, init=global_model, n_iter=1)
    return local


def _refine_exemplar(training, job):
    """Shrunk covariances, then EM with the means frozen, then the duration floor."""
    local, data, pooled = job
    alpha = training.covariance_shrinkage
    local.covars_ = (1 - alpha) * local.covars_ + alpha * pooled
    if training.local_iter > 0:
        local.fit_from(
            data,
            init=local,
            fixed=("means",),
            n_iter=training.local_iter,
            shrinkage=(pooled, alpha),
        )
    local.duration_probs_ = floor_duration_probs(
        local.duration_probs_, training.duration_floor, *local.duration_bounds()
    )
    return local
