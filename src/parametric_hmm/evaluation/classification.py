"""Recognition metrics: position error, classification rate and confusion matrix."""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from typing import NamedTuple

import numpy as np

from .._validation import check_frames

__all__ = ["ConfusionMatrix", "classification_rate", "confusion_matrix", "position_error"]


class ConfusionMatrix(NamedTuple):
    """Result of :func:`confusion_matrix`.

    Parameters
    ----------
    matrix : ndarray of int64, shape (n_labels, n_labels)
        ``matrix[i, j]`` counts the items whose true label is ``labels[i]``
        and whose predicted label is ``labels[j]``.
    labels : tuple
        The label of each row and column.
    """

    matrix: np.ndarray
    labels: tuple


def _as_labels(x, name: str) -> list:
    if isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be a sequence of labels, not a single string ({x!r})")
    try:
        labels = list(x)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of labels (got {type(x).__name__})") from None
    if not labels:
        raise ValueError(f"{name} is empty; it needs at least one label")
    return labels


def _check_label_pairs(predicted, true) -> tuple[list, list]:
    predicted = _as_labels(predicted, "predicted")
    true = _as_labels(true, "true")
    if len(predicted) != len(true):
        raise ValueError(
            f"predicted and true must have the same length (got {len(predicted)} and {len(true)})"
        )
    return predicted, true


def position_error(estimated, true) -> np.ndarray:
    """Euclidean distance between estimated and true settings, row by row.

    Parameters
    ----------
    estimated : array_like of shape (n_items, n_params)
        Estimated settings (e.g. table-top positions, metres). For a single
        setting pass ``p[None, :]``; for 1-D settings ``p[:, None]``.
    true : array_like of shape (n_items, n_params)
        True settings, same units.

    Returns
    -------
    ndarray of shape (n_items,)
        Distance per item (metres).

    Raises
    ------
    ValueError
        If the arrays are not 2-D, empty, non-finite or of different shapes.
    """
    estimated = check_frames(estimated, "estimated", rows="n_items")
    true = check_frames(true, "true", rows="n_items")
    if estimated.shape != true.shape:
        raise ValueError(
            f"estimated and true must have the same shape (got {estimated.shape} and {true.shape})"
        )
    diff = estimated - true
    return np.sqrt(np.sum(diff * diff, axis=1))


def classification_rate(predicted: Iterable[Hashable], true: Iterable[Hashable]) -> float:
    """Fraction of items whose predicted label equals the true label.

    Parameters
    ----------
    predicted : sequence of labels, length n_items
        Predicted labels (``None`` for a rejected item counts as wrong
        unless the true label is ``None`` too).
    true : sequence of labels, length n_items
        True labels.

    Returns
    -------
    float
        The rate in ``[0, 1]``.

    Raises
    ------
    ValueError
        If the sequences are empty or of different lengths.
    TypeError
        If either is a single string instead of a sequence of labels.
    """
    predicted, true = _check_label_pairs(predicted, true)
    return sum(p == t for p, t in zip(predicted, true, strict=True)) / len(true)


def confusion_matrix(predicted, true, labels: Sequence[Hashable] | None = None) -> ConfusionMatrix:
    """Count how the items of each true label were classified.

    Parameters
    ----------
    predicted : sequence of labels, length n_items
        Predicted labels.
    true : sequence of labels, length n_items
        True labels.
    labels : sequence of labels, optional
        Order of the rows and columns; must contain every label that occurs.
        Default: the labels that occur, sorted, with ``None`` (rejected) last.

    Returns
    -------
    ConfusionMatrix
        ``matrix`` of shape (n_labels, n_labels), rows the true and columns
        the predicted labels, and ``labels``. The trace divided by
        ``n_items`` is :func:`classification_rate`.

    Raises
    ------
    ValueError
        If the sequences are empty or of different lengths, ``labels`` has
        duplicates, or a label occurs that ``labels`` lacks.
    TypeError
        If labels of different types cannot be sorted (pass ``labels``).
    """
    predicted, true = _check_label_pairs(predicted, true)
    if labels is None:
        occurring = set(predicted) | set(true)
        try:
            labels = sorted(occurring - {None}) + ([None] if None in occurring else [])
        except TypeError:
            raise TypeError(
                f"the labels {sorted(map(repr, occurring))} cannot be sorted; "
                f"pass labels= to fix their order"
            ) from None
    labels = tuple(labels)
    index = {label: k for k, label in enumerate(labels)}
    if len(index) != len(labels):
        raise ValueError(f"labels contains duplicates: {list(labels)}")
    missing = [label for label in dict.fromkeys(true + predicted) if label not in index]
    if missing:
        raise ValueError(f"labels {missing} occur but are not in labels={list(labels)}")
    matrix = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for p, t in zip(predicted, true, strict=True):
        matrix[index[t], index[p]] += 1
    return ConfusionMatrix(matrix=matrix, labels=labels)
