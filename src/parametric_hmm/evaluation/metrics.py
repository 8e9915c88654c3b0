"""Metrics of the paper's evaluation protocol (docs/design.md §1.6).

Dynamic time warping (:func:`dtw`), the synthesis error of the paper's eq. 3
(:func:`synthesis_error`) and the reference it is measured against, the
average of repetitions (:func:`average_movement`), the position recognition
error (:func:`position_error`), the classification rate
(:func:`classification_rate`) and the confusion matrix
(:func:`confusion_matrix`).

Every function is pure: arrays in, numbers out, inputs never modified. The
DTW recursion runs as a loop compiled with numba or, with the NumPy backend
(see :mod:`parametric_hmm._core.jit`), as a vectorised sweep over anti-diagonals;
both give bit-identical results.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Hashable, Iterable, Sequence
from typing import NamedTuple

import numpy as np

from .._core.jit import BACKEND, compile_kernel
from .._validation import check_frames
from ..hmm.model import LeftRightHMM
from ..preprocessing.resampling import resample

__all__ = [
    "ConfusionMatrix",
    "DTWResult",
    "SynthesisError",
    "average_movement",
    "classification_rate",
    "confusion_matrix",
    "dtw",
    "position_error",
    "synthesis_error",
]


class DTWResult(NamedTuple):
    """Result of :func:`dtw`.

    Attributes
    ----------
    cost : float
        Square root of the smallest sum of squared Euclidean frame distances
        along a warping path, in the units of the inputs (metres).
    path : ndarray of int64, shape (n_pairs, 2)
        The optimal warping path as index pairs ``(i, j)`` (frame ``i`` of the
        first sequence matched to frame ``j`` of the second), from ``(0, 0)``
        to ``(n_a - 1, n_b - 1)``, each step advancing ``i``, ``j`` or both
        by one.
    """

    cost: float
    path: np.ndarray


class SynthesisError(NamedTuple):
    """Result of :func:`synthesis_error`.

    Attributes
    ----------
    rms : float
        The synthesis error of eq. 3: root of the mean over points of the
        per-point mean squared distances, in metres (units of the inputs).
    per_point : ndarray of shape (n_points,)
        Root-mean-square distance of each point along the kept part of the
        warping path, in metres. ``rms == sqrt(mean(per_point ** 2))``.
    """

    rms: float
    per_point: np.ndarray


class ConfusionMatrix(NamedTuple):
    """Result of :func:`confusion_matrix`.

    Attributes
    ----------
    matrix : ndarray of int64, shape (n_labels, n_labels)
        ``matrix[i, j]`` counts the items whose true label is ``labels[i]``
        and whose predicted label is ``labels[j]``.
    labels : tuple
        The label of each row and column.
    """

    matrix: np.ndarray
    labels: tuple


# ---------------------------------------------------------------------------
# Input checks
# ---------------------------------------------------------------------------


def _check_same_dims(a: np.ndarray, b: np.ndarray, names: str) -> None:
    if a.shape[1] != b.shape[1]:
        raise ValueError(
            f"{names} must have the same number of dimensions per frame "
            f"(got {a.shape[1]} and {b.shape[1]})"
        )


def _check_int(value, name: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer (got {value!r})")
    if value < minimum:
        raise ValueError(f"{name} must be at least {minimum} (got {value})")
    return int(value)


def _point_layout(n_dims: int, n_points, point_dim) -> tuple[int, int]:
    """Return ``(n_points, point_dim)`` for frames of ``n_dims`` stacked coordinates."""
    if n_points is None and point_dim is None:
        point_dim = 3
    if point_dim is not None:
        point_dim = _check_int(point_dim, "point_dim", minimum=1)
        if n_dims % point_dim:
            raise ValueError(
                f"frames of {n_dims} coordinates cannot be split into points of "
                f"point_dim={point_dim} coordinates; pass the right point_dim "
                f"(3 for 3-D markers, 2 for planar data)"
            )
        if n_points is not None and _check_int(n_points, "n_points", minimum=1) != (
            n_dims // point_dim
        ):
            raise ValueError(
                f"n_points={n_points} with point_dim={point_dim} needs frames of "
                f"{n_points * point_dim} coordinates (got {n_dims})"
            )
        return n_dims // point_dim, point_dim
    n_points = _check_int(n_points, "n_points", minimum=1)
    if n_dims % n_points:
        raise ValueError(
            f"frames of {n_dims} coordinates cannot hold n_points={n_points} points "
            f"of equal dimension"
        )
    return n_points, n_dims // n_points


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


# ---------------------------------------------------------------------------
# Dynamic time warping kernels
# ---------------------------------------------------------------------------
# Both accumulators fill the padded matrix acc of shape (n_a + 1, n_b + 1):
# acc[i + 1, j + 1] is the smallest sum of squared frame distances over the
# warping paths from (0, 0) to (i, j) inside the band |i - j| <= window, and
# cells outside the band stay +inf. They perform the same floating-point
# operations in the same order, so their results are bit-identical.


@compile_kernel
def _accumulate_loops(a, b, window):
    """Accumulated DTW costs by the textbook double loop (compiled with numba)."""
    n, m, n_dims = a.shape[0], b.shape[0], a.shape[1]
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(n):
        for j in range(max(0, i - window), min(m, i + window + 1)):
            cost = 0.0
            for k in range(n_dims):
                d = a[i, k] - b[j, k]
                cost += d * d
            acc[i + 1, j + 1] = cost + min(acc[i, j], acc[i, j + 1], acc[i + 1, j])
    return acc


def _accumulate_numpy(a, b, window):
    """Accumulated DTW costs, vectorised over each anti-diagonal ``i + j = s``.

    The cells of one anti-diagonal depend only on the two before it, so each
    is computed in one NumPy step: ``n_a + n_b - 1`` steps in all.
    """
    n, m, n_dims = a.shape[0], b.shape[0], a.shape[1]
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for s in range(n + m - 1):
        # rows i with 0 <= i < n, 0 <= s - i < m and |2 i - s| <= window
        i = np.arange(max(0, s - m + 1, -((window - s) // 2)), min(n - 1, s, (s + window) // 2) + 1)
        j = s - i
        cost = np.zeros(i.size)
        for k in range(n_dims):
            d = a[i, k] - b[j, k]
            cost += d * d
        acc[i + 1, j + 1] = cost + np.minimum(np.minimum(acc[i, j], acc[i, j + 1]), acc[i + 1, j])
    return acc


def _backtrack_python(acc):
    """Optimal warping path from a padded accumulated-cost matrix.

    Walks back from the end, preferring the diagonal step on ties, then the
    step that moves back in the first sequence.
    """
    i, j = acc.shape[0] - 1, acc.shape[1] - 1
    path = np.empty((i + j - 1, 2), dtype=np.int64)
    k = path.shape[0] - 1
    path[k, 0] = i - 1
    path[k, 1] = j - 1
    while i > 1 or j > 1:
        diagonal, up, left = acc[i - 1, j - 1], acc[i - 1, j], acc[i, j - 1]
        if diagonal <= up and diagonal <= left:
            i -= 1
            j -= 1
        elif up <= left:
            i -= 1
        else:
            j -= 1
        k -= 1
        path[k, 0] = i - 1
        path[k, 1] = j - 1
    return path[k:]


_backtrack_loops = compile_kernel(_backtrack_python)

IMPLEMENTATIONS = {
    "loops": (_accumulate_loops, _backtrack_loops),
    "numpy": (_accumulate_numpy, _backtrack_python),
}
"""Both forms of the DTW kernels as ``(accumulate, backtrack)``, for parity tests."""

_ACTIVE = IMPLEMENTATIONS["loops" if BACKEND == "numba" else "numpy"]


# ---------------------------------------------------------------------------
# Public metrics
# ---------------------------------------------------------------------------


def dtw(a, b, window: int | None = None) -> DTWResult:
    """Dynamic time warping of two sequences of frames.

    Finds the monotone, continuous warping path that minimises the sum of
    the *squared* Euclidean distances between matched frames. That is the
    quantity eq. 3 of the paper averages (see :func:`synthesis_error`), and
    the convention of dtaidistance and tslearn.

    Parameters
    ----------
    a : array_like of shape (n_a, n_dims) or (n_a,)
        First sequence, one frame per row (metres). A 1-D array is one
        coordinate per frame.
    b : array_like of shape (n_b, n_dims) or (n_b,)
        Second sequence, with the same ``n_dims``.
    window : int, optional
        Sakoe-Chiba band radius in frames: frame ``i`` of ``a`` may be
        matched to frame ``j`` of ``b`` only if ``|i - j| <= window``. Must be
        at least ``|n_a - n_b|`` so that the last pair is reachable;
        ``window=0`` is the lock-step (Euclidean) match of equal lengths.
        None (default) means no band.

    Returns
    -------
    DTWResult
        ``cost``: the square root of the minimal sum of squared frame
        distances (metres), so ``cost <= ||a - b||`` (Frobenius norm) for
        equal lengths; ``path``: the optimal index pairs, shape (n_pairs, 2).

    Raises
    ------
    ValueError
        If an input is not 1-D or 2-D, is empty, holds NaN or infinite
        values, the dimensions differ, or the band is narrower than the
        length difference.
    TypeError
        If ``window`` is not an integer.

    Notes
    -----
    Time ``O(n_a * n_b * n_dims)`` (only the band with a window) and memory
    ``O(n_a * n_b)`` for the accumulated costs. Among equally good paths
    the one preferring diagonal steps, then steps in ``a``, is returned.

    Examples
    --------
    >>> result = dtw([0.0, 1.0, 2.0], [0.0, 1.0, 1.0, 2.0])
    >>> result.cost
    0.0
    >>> result.path.tolist()
    [[0, 0], [1, 1], [1, 2], [2, 3]]
    """
    a = check_frames(a, "a", allow_1d=True)
    b = check_frames(b, "b", allow_1d=True)
    _check_same_dims(a, b, "a and b")
    n, m = a.shape[0], b.shape[0]
    if window is None:
        band = max(n, m)
    else:
        band = _check_int(window, "window", minimum=0)
        if band < abs(n - m):
            raise ValueError(
                f"window={band} is narrower than the length difference |{n} - {m}| = "
                f"{abs(n - m)}, so no warping path fits the band; use window >= {abs(n - m)}"
            )
    accumulate, backtrack = _ACTIVE
    acc = accumulate(a, b, band)
    return DTWResult(cost=math.sqrt(acc[n, m]), path=backtrack(acc))


def synthesis_error(
    synth,
    reference,
    n_points: int | None = None,
    trim: float = 0.1,
    *,
    point_dim: int | None = None,
) -> SynthesisError:
    """Synthesis error of eq. 3: RMS point distance after time warping.

    Both curves are time-warped onto each other by :func:`dtw` over whole
    frames. Along the warping path, the squared distance of each point is
    averaged over the matched pairs, skipping the pairs whose *reference*
    frame lies in the first or last ``trim`` fraction of the reference (the
    rest phases, where timing is arbitrary). The mean over points is taken
    and then the root.

    Frame ``l`` of a reference of ``T`` frames lies in the first ``trim``
    fraction if its centre ``(l + 1/2) / T`` is below ``trim`` and in the last
    if it is above ``1 - trim``; for ``T = 100`` and ``trim = 0.1`` frames 10
    to 89 are kept.

    Parameters
    ----------
    synth : array_like of shape (n_synth, n_points * point_dim)
        Synthesized movement, point ``k`` in columns
        ``k * point_dim : (k + 1) * point_dim`` (metres).
    reference : array_like of shape (n_reference, n_points * point_dim)
        Reference movement, e.g. :func:`average_movement` of the test
        repetitions at the same setting (metres).
    n_points : int, optional
        Number of points per frame. Together with ``point_dim`` it only
        fixes the layout; give either (or both, as a check). Default:
        ``n_dims // point_dim``.
    trim : float, default 0.1
        Fraction of the reference ignored at each end, in ``[0, 0.5)``.
    point_dim : int, optional
        Coordinates per point: 3 for 3-D markers (the default when neither
        is given), 2 for planar data such as LASA handwriting. Default when
        only ``n_points`` is given: ``n_dims // n_points``.

    Returns
    -------
    SynthesisError
        ``rms`` (float, metres) and ``per_point`` (shape (n_points,), metres)
        with ``rms == sqrt(mean(per_point ** 2))``. For one point this is
        the RMS distance of that point.

    Raises
    ------
    ValueError
        If the inputs are not 2-D, empty, non-finite or of different
        widths, the layout does not split the frame, ``trim`` is outside
        ``[0, 0.5)``, or ``trim`` leaves no reference frame.
    """
    synth = check_frames(synth, "synth")
    reference = check_frames(reference, "reference")
    _check_same_dims(synth, reference, "synth and reference")
    n_points, point_dim = _point_layout(synth.shape[1], n_points, point_dim)
    if not isinstance(trim, numbers.Real) or not 0.0 <= trim < 0.5:
        raise ValueError(f"trim must be a fraction in [0, 0.5) (got {trim!r})")
    n_reference = reference.shape[0]
    centre = (np.arange(n_reference) + 0.5) / n_reference
    kept_frames = (centre >= trim) & (centre <= 1.0 - trim)
    if not kept_frames.any():
        raise ValueError(
            f"trim={trim} leaves no frame of the {n_reference}-frame reference; "
            f"use a smaller trim or a longer reference"
        )
    path = dtw(synth, reference).path
    path = path[kept_frames[path[:, 1]]]
    diff = (synth[path[:, 0]] - reference[path[:, 1]]).reshape(-1, n_points, point_dim)
    mean_squared = np.mean(np.sum(diff * diff, axis=2), axis=0)
    return SynthesisError(rms=math.sqrt(np.mean(mean_squared)), per_point=np.sqrt(mean_squared))


# The reference average is trained on repetitions resampled to
# _FRAMES_PER_STATE * n_states frames with state durations 1..4 frames. The
# mean duration 2 is the geometric mean of the bounds, so each state may run
# up to twice as fast or twice as slow as on average: room for the
# repetitions' timing differences, symmetric on a log scale, while all
# lengths from n_states to 4 * n_states stay feasible.
_FRAMES_PER_STATE = 2
_MIN_DURATION = 1
_MAX_DURATION = 4


def average_movement(
    sequences: Sequence,
    n_states: int = 80,
    *,
    n_frames: int | None = None,
    n_iter: int = 100,
    tol: float = 1e-4,
) -> np.ndarray:
    """Average of repetitions as the state-mean curve of a left-right HMM.

    The paper's reference for the synthesis error (docs/design.md §1.6): the
    repetitions are resampled to ``2 * n_states`` frames, a left-right HMM
    with ``n_states`` diagonal-covariance states and durations of 1 to 4
    frames (mean 2, so each state may run twice as fast or slow) is trained
    on them, and its state means, placed at the centres of their expected
    durations, are joined by a shape-preserving cubic (PCHIP) that is held
    at the first and last mean beyond the outer state centres. Unlike the
    frame-wise mean of resampled repetitions, the states align the
    repetitions' phases before averaging.

    Parameters
    ----------
    sequences : sequence of array_like, each of shape (n_frames_k, n_dims)
        The repetitions (metres), at least 2 frames each.
    n_states : int, default 80
        Number of HMM states (the paper uses 80).
    n_frames : int, optional
        Length of the returned curve. Default: the mean length of the
        repetitions, rounded.
    n_iter : int, default 100
        Maximum number of Baum-Welch iterations.
    tol : float, default 1e-4
        Convergence threshold on the log-likelihood gain.

    Returns
    -------
    ndarray of shape (n_frames, n_dims)
        The average movement (metres), first frame at the start of the
        movement and last frame at its end.

    Raises
    ------
    ValueError
        If ``sequences`` is empty, a repetition is not a finite 2-D array
        of at least 2 frames, the repetitions differ in ``n_dims``, or
        ``n_states`` or ``n_frames`` is below 2.

    Warns
    -----
    parametric_hmm.ConvergenceWarning
        If Baum-Welch stops at ``n_iter`` iterations.
    """
    repetitions = _as_repetitions(sequences)
    n_states = _check_int(n_states, "n_states", minimum=2)
    if n_frames is None:
        n_frames = round(np.mean([len(x) for x in repetitions]))
    n_frames = _check_int(n_frames, "n_frames", minimum=2)
    length = _FRAMES_PER_STATE * n_states
    model = LeftRightHMM(
        n_states=n_states,
        min_duration=_MIN_DURATION,
        max_duration=_MAX_DURATION,
        covariance_type="diag",
        n_iter=n_iter,
        tol=tol,
    ).fit([resample(x, length) for x in repetitions])
    return model.mean_trajectory(n_frames)


def _as_repetitions(sequences) -> list[np.ndarray]:
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        raise TypeError(
            "sequences must be a list of (n_frames, n_dims) arrays, not one 2-D array; "
            "wrap a single repetition as [X]"
        )
    repetitions = [check_frames(x, f"sequences[{k}]") for k, x in enumerate(sequences)]
    if not repetitions:
        raise ValueError("sequences is empty; pass at least one repetition")
    for k, x in enumerate(repetitions):
        _check_same_dims(repetitions[0], x, f"sequences[0] and sequences[{k}]")
        if x.shape[0] < 2:
            raise ValueError(f"sequences[{k}] has {x.shape[0]} frame; it needs at least 2")
    return repetitions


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
