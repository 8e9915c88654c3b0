"""The reach-to-grasp trials of a benchmark run, the clock that cuts them, and the folds.

Each trial is its published reach window (``RtG_onset_end.csv``) at 60 Hz,
from the right side's joints: both shoulders, the neck, the right elbow and
wrist and the 21 right-hand joints (the left hand is often out of view and
would drop whole trials). A fraction f of the reach keeps the frames up to
``onset + f * (end - onset)``: the first ``floor(f * (n - 1)) + 1`` frames
of a window of n frames (at least 2).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from parametric_hmm.datasets import load_reach_to_grasp
from parametric_hmm.datasets.reach_to_grasp import REACH_TO_GRASP_EDGES

__all__ = [
    "FRACTIONS",
    "JOINTS",
    "SIZES",
    "Fold",
    "GraspData",
    "cut",
    "leave_one_participant_out",
    "load_grasp_data",
    "mixed_folds",
    "nearest_size",
    "participant_split",
]

FRACTIONS = (0.2, 0.4, 0.6, 0.8, 1.0)
"""Fractions of the published reach window at which every method is scored."""

SIZES = tuple(REACH_TO_GRASP_EDGES)
"""The size classes, ``("S", "M", "L")``."""

_HAND = tuple(
    f"R{finger}{joint}"
    for finger, joints in (
        ("Thumb", ("1CMC", "2Knuckles", "3IP", "4FingerTip")),
        ("Index", ("1Knuckles", "2PIP", "3DIP", "4FingerTip")),
        ("Middle", ("1Knuckles", "2PIP", "3DIP", "4FingerTip")),
        ("Ring", ("1Knuckles", "2PIP", "3DIP", "4FingerTip")),
        ("Pinky", ("1Knuckles", "2PIP", "3DIP", "4FingerTip")),
    )
    for joint in joints
)
JOINTS = ("Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "RPalmBase", *_HAND)
"""Joints a run loads (the loader keeps them in file order)."""


class GraspData(NamedTuple):
    """The trials of a run."""

    movements: object
    """MovementSet of the reach windows, (n_frames, 2 * n_joints) pixels."""
    sizes: np.ndarray
    """Size letter of every trial, shape (n_trials,)."""
    participants: np.ndarray
    """Participant of every trial, shape (n_trials,)."""
    files: list
    """File name of every trial."""


class Fold(NamedTuple):
    """One train/test split: row indices into the run's trials."""

    name: str
    train: np.ndarray
    test: np.ndarray


def load_grasp_data(root, participants=None) -> GraspData:
    """The reach windows of ``participants`` (default: every ``P<i>`` folder found)."""
    movements = load_reach_to_grasp(root, participants=participants, joints=JOINTS)
    edges = movements.settings[:, 0]
    return GraspData(
        movements,
        np.array([nearest_size(e) for e in edges]),
        np.array(movements.subjects),
        list(movements.metadata["files"]),
    )


def nearest_size(edge: float) -> str:
    """The size letter whose cube edge (m) is nearest ``edge``."""
    return min(SIZES, key=lambda size: abs(REACH_TO_GRASP_EDGES[size] - float(edge)))


def cut(X, fraction: float) -> np.ndarray:
    """The frames of a reach window X up to ``fraction`` of its duration (at least 2)."""
    n = max(2, int(np.floor(fraction * (len(X) - 1) + 1e-9)) + 1)
    return X[: min(n, len(X))]


def leave_one_participant_out(data: GraspData) -> list[Fold]:
    """One fold per participant: trained on the others."""
    rows = np.arange(len(data.sizes))
    return [
        Fold(p, rows[data.participants != p], rows[data.participants == p])
        for p in dict.fromkeys(data.participants)
    ]


def participant_split(data: GraspData, train, test) -> list[Fold]:
    """One fold: trained on the ``train`` participants, tested on ``test``."""
    train, test = ({f"P{str(p).upper().lstrip('P')}" for p in group} for group in (train, test))
    if train & test:
        raise ValueError(f"participants {sorted(train & test)} are in both train and test")
    rows = np.arange(len(data.sizes))
    name = "+".join(sorted(test))
    return [Fold(name, rows[np.isin(data.participants, list(train))],
                 rows[np.isin(data.participants, list(test))])]  # fmt: skip


def mixed_folds(data: GraspData, n_folds: int = 5, seed: int = 0) -> list[Fold]:
    """``n_folds`` folds stratified by size, people mixed (seeded shuffle)."""
    rng = np.random.default_rng(seed)
    fold_of = np.empty(len(data.sizes), dtype=int)
    for size in SIZES:
        rows = rng.permutation(np.flatnonzero(data.sizes == size))
        fold_of[rows] = np.arange(len(rows)) % n_folds
    rows = np.arange(len(data.sizes))
    return [Fold(f"fold{k + 1}", rows[fold_of != k], rows[fold_of == k]) for k in range(n_folds)]
