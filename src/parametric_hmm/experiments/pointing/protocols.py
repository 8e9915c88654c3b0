"""The data of a pointing benchmark, its folds, and one fold as a pure function.

Three protocols split the trials into training and test trials:

* :func:`leave_one_participant_out`: one fold per participant found, that
  person's trials tested, everyone else's trained on (what a deployed system
  faces: a new person);
* :func:`participant_split`: one fold, given training and test participants;
* :func:`thesis_folds`: 5 folds over all trials, stratified by target, people
  mixed (the thesis's protocol as far as it is stated).

:func:`run_fold` fits one method on a fold's training trials and predicts
every test trial, complete and after the early fractions of its frames. It is
a pure function of its arguments (no globals, no parallelism inside), so a
scheduler may run folds as separate tasks.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from parametric_hmm import ConvergenceWarning
from parametric_hmm._validation import check_count
from parametric_hmm.datasets import (
    DroppedTrialsWarning,
    MovementSet,
    VRPointingParticipant,
    load_vr_pointing,
    load_vr_pointing_participants,
)

from .registry import MethodSpec, make_method

__all__ = [
    "EARLY_FRACTIONS",
    "Fold",
    "FoldResult",
    "PointingData",
    "leave_one_participant_out",
    "participant_split",
    "prefix",
    "run_fold",
    "thesis_folds",
]

EARLY_FRACTIONS: tuple[float, ...] = (0.25, 0.5, 0.75, 1.0)
"""Fractions of each test trial's frames after which the target is predicted."""


@dataclass(frozen=True)
class PointingData:
    """Trials, their dataset ids and what is known of every participant.

    Attributes
    ----------
    movements : MovementSet
        The kept trials (:func:`~parametric_hmm.datasets.load_vr_pointing`).
    trials : ndarray of int, shape (K,)
        The dataset's trial id of each sequence.
    people : dict of str to VRPointingParticipant
        Body measurements and calibration frames of every participant loaded.
    dropped : list of dict
        The broken trials left out, ``{participant, trial, reason, detail}``.
    """

    movements: MovementSet
    trials: np.ndarray
    people: dict
    dropped: list

    @classmethod
    def load(cls, root, participants: Iterable | None = None, rate: float = 50.0) -> PointingData:
        """Read a capture; the dropped trials are kept in :attr:`dropped`, not warned about."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DroppedTrialsWarning)
            movements = load_vr_pointing(root, participants=participants, rate=rate)
        people = load_vr_pointing_participants(root, movements.metadata["participants"])
        trials = np.array([trial for _, trial in movements.metadata["trials"]], dtype=np.int64)
        return cls(movements, trials, people, movements.metadata["dropped"])

    @property
    def subjects(self) -> np.ndarray:
        """Participant id of each trial, array of str, shape (K,)."""
        return np.array(self.movements.subjects)

    @property
    def participants(self) -> list[str]:
        """The participant ids, in the order loaded."""
        return list(self.people)

    @property
    def targets(self) -> np.ndarray:
        """The distinct targets, array of shape (n_targets, 3), metres, sorted by z, y, x."""
        unique = np.unique(self.movements.settings, axis=0)
        return unique[np.lexsort(unique.T)]


class Fold(NamedTuple):
    """Which trials (indices into :attr:`PointingData.movements`) train and test."""

    name: str
    train: np.ndarray
    test: np.ndarray


class FoldResult(NamedTuple):
    """What one method predicted on one fold."""

    method: str
    fold: str
    test: np.ndarray
    """(n,) int: indices of the test trials."""
    predictions: np.ndarray
    """(n, 3): predicted target position from the complete trial, metres."""
    early: dict
    """fraction -> (n, 3) predictions from the first fraction of the frames (empty if the
    method cannot predict from an unfinished movement)."""
    fit_seconds: float
    predict_ms: float
    """Median wall time of one complete-trial prediction, milliseconds."""
    not_converged: int = 0
    """ConvergenceWarnings raised while fitting (counted, not raised)."""


# ----------------------------------------------------------------- protocols


def leave_one_participant_out(data: PointingData) -> list[Fold]:
    """One fold per participant: their trials tested, all others' trained on."""
    subjects = data.subjects
    if len(data.participants) < 2:
        raise ValueError(
            f"leave-one-participant-out needs at least 2 participants (got {data.participants})"
        )
    return [
        Fold(f"participant {pid}", np.flatnonzero(subjects != pid), np.flatnonzero(subjects == pid))
        for pid in data.participants
    ]


def participant_split(data: PointingData, train: Iterable, test: Iterable) -> list[Fold]:
    """One fold: the given participants' trials train, the others given test.

    Raises
    ------
    ValueError
        If a participant is unknown, a list is empty, or they overlap.
    """
    train_ids, test_ids = _ids(data, train, "train"), _ids(data, test, "test")
    common = sorted(set(train_ids) & set(test_ids), key=int)
    if common:
        raise ValueError(f"participants {', '.join(common)} are in both --train and --test")
    subjects = data.subjects
    name = f"train {','.join(train_ids)} / test {','.join(test_ids)}"
    return [
        Fold(
            name,
            np.flatnonzero(np.isin(subjects, train_ids)),
            np.flatnonzero(np.isin(subjects, test_ids)),
        )
    ]


def thesis_folds(data: PointingData, n_folds: int = 5, seed: int = 0) -> list[Fold]:
    """``n_folds`` folds over all trials, stratified by target, people mixed.

    Each target's trials are shuffled (``seed``) and dealt round-robin to the
    folds, so every fold holds about 1 / n_folds of every target.
    """
    check_count(n_folds, "n_folds", minimum=2)
    rng = np.random.default_rng(seed)
    parameters = data.movements.settings
    fold_of = np.empty(len(parameters), dtype=np.int64)
    offset = 0
    for target in data.targets:
        members = np.flatnonzero(np.all(parameters == target, axis=1))
        fold_of[rng.permutation(members)] = (offset + np.arange(len(members))) % n_folds
        offset += len(members)  # continue the deal so fold sizes stay balanced
    everything = np.arange(len(parameters))
    return [
        Fold(f"fold {k + 1}/{n_folds}", everything[fold_of != k], everything[fold_of == k])
        for k in range(n_folds)
    ]


def _ids(data: PointingData, ids: Iterable, name: str) -> list[str]:
    if isinstance(ids, str):
        ids = [part for part in ids.split(",") if part.strip()]
    result = [str(int(str(pid).strip())) if str(pid).strip().isdigit() else str(pid) for pid in ids]
    if not result:
        raise ValueError(f"--{name} must name at least one participant")
    unknown = [pid for pid in result if pid not in data.people]
    if unknown:
        raise ValueError(
            f"--{name} names participants {', '.join(unknown)} that are not in the data; "
            f"found {', '.join(data.participants)}"
        )
    return result


# ---------------------------------------------------------------------- folds


def prefix(X: np.ndarray, fraction: float) -> np.ndarray:
    """The first ``ceil(fraction * T)`` frames of X (at least 2)."""
    return X[: max(2, math.ceil(fraction * len(X) - 1e-9))]


def run_fold(
    spec: MethodSpec,
    train: np.ndarray,
    test: np.ndarray,
    data: PointingData,
    *,
    fold: str = "",
    fractions: Iterable[float] = EARLY_FRACTIONS,
) -> FoldResult:
    """Fit one method on the training trials, predict every test trial.

    The method sees the training trials and the calibration frames and body
    measurements of *every* participant (a deployed system has those of a
    new user), never a test trial's target.

    Parameters
    ----------
    spec : MethodSpec
        The method and its options.
    train, test : array of int
        Indices into ``data.movements``.
    data : PointingData
    fold : str
        Name of the fold, for the result.
    fractions : iterable of float in (0, 1]
        Early fractions to predict at (only if the method supports
        unfinished movements); 1.0 is the complete trial.

    Returns
    -------
    FoldResult
    """
    train, test = np.asarray(train, dtype=np.int64), np.asarray(test, dtype=np.int64)
    if len(train) == 0 or len(test) == 0:
        raise ValueError(f"a fold needs training and test trials (got {len(train)}, {len(test)})")
    if np.intersect1d(train, test).size:
        raise ValueError("a trial may not be both a training and a test trial")
    method = make_method(spec)
    people: Mapping[str, VRPointingParticipant] = data.people
    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        method.fit(data.movements[train], people)
    fit_seconds = time.perf_counter() - started
    for item in caught:  # anything but non-convergence (counted below) is passed on
        if not issubclass(item.category, ConvergenceWarning):
            warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)
    not_converged = sum(issubclass(item.category, ConvergenceWarning) for item in caught)
    subjects = data.subjects
    sequences = data.movements.sequences
    predictions = np.empty((len(test), 3))
    durations = np.empty(len(test))
    for row, k in enumerate(test):
        started = time.perf_counter()
        predictions[row] = method.predict(sequences[k], people[subjects[k]])
        durations[row] = time.perf_counter() - started
    early = {}
    if method.predicts_early:
        for fraction in fractions:
            if fraction >= 1.0:
                early[float(fraction)] = predictions.copy()
                continue
            early[float(fraction)] = np.array(
                [
                    method.predict(
                        prefix(sequences[k], fraction), people[subjects[k]], complete=False
                    )
                    for k in test
                ]
            )
    return FoldResult(
        spec.name,
        fold,
        test,
        predictions,
        early,
        fit_seconds,
        1e3 * float(np.median(durations)),
        not_converged,
    )
