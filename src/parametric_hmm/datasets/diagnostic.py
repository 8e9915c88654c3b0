"""A non-HMM baseline: can one diagnostic feature tell pointing from grasping?

The feature is where the index fingertip is at the end of the reach, taken
as the frame in which it is farthest from where it started. A 1-nearest-
neighbour classifier learns it from a training set and labels a test set.
The paper's point is that such diagnostic features fail on real movements
(pointing at a far position ends where grasping a nearer one does), while
the parametric HMM, which models the whole movement, succeeds; on the
simulated data this baseline stays well below the PHMM's classification
rate (see the manual's data page).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .movement_set import MovementSet

__all__ = ["DiagnosticBaseline", "diagnostic_baseline", "diagnostic_feature"]


class DiagnosticBaseline(NamedTuple):
    """Result of :func:`diagnostic_baseline`.

    Parameters
    ----------
    accuracy : float
        Fraction of test sequences labelled correctly, in [0, 1].
    predicted : list of str
        The 1-NN label of each test sequence.
    labels : list of str
        The true label of each test sequence.
    """

    accuracy: float
    predicted: list
    labels: list


def diagnostic_feature(X, point_columns: slice) -> np.ndarray:
    """Position of a point in the frame where it is farthest from its first position.

    Parameters
    ----------
    X : array-like of shape (n_frames, n_dims)
        One movement.
    point_columns : slice
        The point's columns, e.g. ``movements.point_columns("index_tip")``.

    Returns
    -------
    ndarray of shape (n_axes,)
        The point's coordinates in that frame (metres for motion capture).
    """
    path = np.asarray(X, dtype=float)[:, point_columns]
    if path.ndim != 2 or path.shape[1] == 0:
        raise ValueError(f"point_columns must select a point's columns (got {point_columns})")
    farthest = np.argmax(np.sum((path - path[0]) ** 2, axis=1))
    return path[farthest].copy()


def diagnostic_baseline(
    train: MovementSet, test: MovementSet, *, point: str = "index_tip"
) -> DiagnosticBaseline:
    """Classify ``test`` by the 1-nearest neighbour in ``train`` of one diagnostic feature.

    The feature of a movement is :func:`diagnostic_feature` of ``point``;
    the distance is Euclidean; ties go to the first training sequence.

    Parameters
    ----------
    train, test : MovementSet
        Labelled movements with the same points.
    point : str, default "index_tip"

    Returns
    -------
    DiagnosticBaseline
    """
    for name, movements in (("train", train), ("test", test)):
        if not isinstance(movements, MovementSet):
            raise TypeError(f"{name} must be a MovementSet (got {type(movements).__name__})")
    if train.point_names != test.point_names:
        raise ValueError(
            f"train and test must track the same points: {train.point_names} vs {test.point_names}"
        )
    columns = train.point_columns(point)
    known = np.array([diagnostic_feature(X, columns) for X in train])
    asked = np.array([diagnostic_feature(X, columns) for X in test])
    distances = np.sum((asked[:, None, :] - known[None, :, :]) ** 2, axis=2)
    train_labels = train.labels
    predicted = [train_labels[i] for i in np.argmin(distances, axis=1)]
    labels = test.labels
    accuracy = float(np.mean([p == t for p, t in zip(predicted, labels, strict=True)]))
    return DiagnosticBaseline(accuracy, predicted, labels)
