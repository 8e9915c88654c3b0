"""Dynamic time warping (:func:`dtw`) and its two kernels.

The DTW recursion runs as a loop compiled with numba or, with the NumPy
backend (see :mod:`parametric_hmm._core.jit`), as a vectorised sweep over
anti-diagonals; both give bit-identical results.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._core.jit import BACKEND, compile_kernel
from .._validation import check_frames
from ._checks import check_integer, check_same_dims

__all__ = ["DTWResult", "dtw"]


class DTWResult(NamedTuple):
    """Result of :func:`dtw`.

    Parameters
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
    check_same_dims(a, b, "a and b")
    n, m = a.shape[0], b.shape[0]
    if window is None:
        band = max(n, m)
    else:
        band = check_integer(window, "window", minimum=0)
        if band < abs(n - m):
            raise ValueError(
                f"window={band} is narrower than the length difference |{n} - {m}| = "
                f"{abs(n - m)}, so no warping path fits the band; use window >= {abs(n - m)}"
            )
    accumulate, backtrack = _ACTIVE
    acc = accumulate(a, b, band)
    return DTWResult(cost=math.sqrt(acc[n, m]), path=backtrack(acc))
