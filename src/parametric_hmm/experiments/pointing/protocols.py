"""The data of a pointing benchmark, its folds, and one fold as a pure function.

Three protocols split the trials into training and test trials:

* :func:`leave_one_participant_out`: one fold per participant found, that
  person's trials tested, everyone else's trained on (what a deployed system
  faces: a new person);
* :func:`participant_split`: one fold, given training and test participants;
* :func:`thesis_folds`: 5 folds over all trials, stratified by target, people
  mixed (the thesis's protocol as far as it is stated).

:func:`run_fold` fits one method on a fold's training trials and predicts
every test trial, complete and cut at fractions of the movement on the
scoring clock of :mod:`.clock`; a method that adapts is then adapted to each
test person on some of their unlabelled trials and scored on the others. It is
a pure function of its arguments (no globals, no parallelism inside), so a
scheduler may run folds as separate tasks.
"""

from __future__ import annotations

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

from .clock import MOVEMENT_FRACTIONS, cut_frame, movement_clock
from .registry import MethodSpec, make_method

__all__ = [
    "ADAPTATION_LEVELS",
    "Adapted",
    "Fold",
    "FoldResult",
    "PointingData",
    "Scored",
    "adaptation_sets",
    "early_movement",
    "leave_one_participant_out",
    "participant_split",
    "run_fold",
    "thesis_folds",
]

ADAPTATION_LEVELS: tuple = (5, 10, "all")
"""Unlabelled trials of a test person adapted on: the first k by trial id, or all."""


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


class Scored(NamedTuple):
    """A method's predictions on some test trials: complete and on the movement's clock."""

    test: np.ndarray
    """(n,) int: indices of the trials."""
    predictions: np.ndarray
    """(n, 3): predicted target position from the complete trial, metres."""
    early: dict
    """fraction of the movement -> (n, 3) predictions from the frames up to its cut (empty
    if the method cannot predict from an unfinished movement)."""
    eyes: dict
    """fraction -> (n, 3) the headset at each cut frame, metres."""


def early_movement(method, sequences, people, fractions, eye, finger):
    """Predictions of unfinished movements cut on the scoring clock (:mod:`.clock`).

    Parameters
    ----------
    method : PointingMethod
    sequences : list of arrays of shape (n_frames_k, 21), metres
    people : list of VRPointingParticipant, one per sequence
    fractions : iterable of float in [0, 1]
    eye, finger : slice
        The headset's and the fingertip's columns.

    Returns
    -------
    early, eyes : dict of fraction -> array of shape (n, 3)
    """
    spans = [movement_clock(X, finger) for X in sequences]
    early, eyes = {}, {}
    for fraction in fractions:
        cuts = [cut_frame(onset, end, fraction) for onset, end in spans]
        early[float(fraction)] = np.array(
            [
                method.predict(X[: cut + 1], person, complete=False)
                for X, person, cut in zip(sequences, people, cuts, strict=True)
            ]
        ).reshape(-1, 3)
        eyes[float(fraction)] = np.array(
            [X[cut, eye] for X, cut in zip(sequences, cuts, strict=True)]
        ).reshape(-1, 3)
    return early, eyes


def adaptation_sets(data: PointingData, test: np.ndarray, level) -> dict:
    """For each test person, the trials adapted on at one level and the trials scored.

    ``level`` is a number k (the person's first k test trials by trial id,
    the recording order, adapted on; the others scored) or ``"all"``
    (adapted on every one of their trials and scored on all: transductive).

    Returns
    -------
    dict of str to (array of int, array of int)
        person -> (indices adapted on, indices scored), into ``data.movements``.
    """
    subjects = data.subjects[test]
    sets = {}
    for person in sorted(set(subjects), key=lambda pid: (len(pid), pid)):
        mine = test[subjects == person]
        mine = mine[np.argsort(data.trials[mine], kind="stable")]
        if level == "all":
            sets[person] = (mine, mine)
        else:
            sets[person] = (mine[: int(level)], mine[int(level) :])
    return sets


class Adapted(NamedTuple):
    """A method's predictions after adapting to each test person at one level."""

    scored: Scored
    trials: dict
    """person -> list of the dataset's trial ids adapted on."""
    seconds: float
    """Median wall time of one adaptation (one person), seconds."""


class FoldResult(NamedTuple):
    """What one method predicted on one fold."""

    method: str
    fold: str
    scored: Scored
    fit_seconds: float
    predict_ms: float
    """Median wall time of one complete-trial prediction, milliseconds."""
    not_converged: int = 0
    """ConvergenceWarnings raised while fitting (counted, not raised)."""
    adapted: Mapping | None = None
    """adaptation level (5, 10, "all") -> :class:`Adapted` (``None`` or empty if the method
    cannot adapt)."""

    @property
    def test(self) -> np.ndarray:
        return self.scored.test

    @property
    def predictions(self) -> np.ndarray:
        return self.scored.predictions


def _score(method, test, data, fractions) -> tuple[Scored, np.ndarray]:
    """Predictions of the test trials (complete, then early) and each complete one's time."""
    people = [data.people[pid] for pid in data.subjects[test]]
    sequences = [data.movements.sequences[k] for k in test]
    predictions = np.empty((len(test), 3))
    durations = np.empty(len(test))
    for row, (X, person) in enumerate(zip(sequences, people, strict=True)):
        started = time.perf_counter()
        predictions[row] = method.predict(X, person)
        durations[row] = time.perf_counter() - started
    early, eyes = {}, {}
    if method.predicts_early:
        movements = data.movements
        early, eyes = early_movement(
            method,
            sequences,
            people,
            fractions,
            movements.point_columns("headset"),
            movements.point_columns("index_finger"),
        )
    return Scored(test, predictions, early, eyes), durations


def run_fold(
    spec: MethodSpec,
    train: np.ndarray,
    test: np.ndarray,
    data: PointingData,
    *,
    fold: str = "",
    fractions: Iterable[float] = MOVEMENT_FRACTIONS,
    levels: Iterable = ADAPTATION_LEVELS,
) -> FoldResult:
    """Fit one method on the training trials, predict every test trial, adapt and predict again.

    The method sees the training trials and the calibration frames and body
    measurements of *every* participant (a deployed system has those of a
    new user), never a test trial's target. A method that adapts
    (``adapts = True``) is then adapted to each test person on their
    unlabelled trials at each level (:func:`adaptation_sets`) and scored on
    the others.

    Parameters
    ----------
    spec : MethodSpec
        The method and its options.
    train, test : array of int
        Indices into ``data.movements``.
    data : PointingData
    fold : str
        Name of the fold, for the result.
    fractions : iterable of float in [0, 1]
        Fractions of the movement to predict at (only if the method supports
        unfinished movements), on the scoring clock of :mod:`.clock`.
    levels : iterable of int or "all"
        Adaptation levels (only if the method adapts).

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
    fractions = tuple(fractions)
    scored, durations = _score(method, test, data, fractions)
    adapted = {}
    if getattr(method, "adapts", False):
        for level in levels:
            adapted[level] = _adapt(method, test, data, fractions, level)
    return FoldResult(
        spec.name,
        fold,
        scored,
        fit_seconds,
        1e3 * float(np.median(durations)),
        not_converged,
        adapted,
    )


def _adapt(method, test, data, fractions, level) -> Adapted:
    """Adapt to each test person at one level and score their other trials."""
    parts, trials, seconds = [], {}, []
    sequences = data.movements.sequences
    for person, (adapt_on, scored_on) in adaptation_sets(data, test, level).items():
        trials[person] = [int(t) for t in data.trials[adapt_on]]
        if len(scored_on) == 0:
            continue
        started = time.perf_counter()
        personal = method.adapt([sequences[k] for k in adapt_on], data.people[person])
        seconds.append(time.perf_counter() - started)
        parts.append(_score(personal, scored_on, data, fractions)[0])
    scored = Scored(
        np.concatenate([p.test for p in parts]),
        np.concatenate([p.predictions for p in parts]),
        {f: np.concatenate([p.early[f] for p in parts]) for f in parts[0].early},
        {f: np.concatenate([p.eyes[f] for p in parts]) for f in parts[0].eyes},
    )
    return Adapted(scored, trials, float(np.median(seconds)))
