"""Leave-one-out folds and the scores of a synthesis against a held-out demonstration."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from parametric_hmm.datasets import resample
from parametric_hmm.evaluation import synthesis_error

SCORE_SAMPLES = 1000
"""Both trajectories are resampled to this many samples before the RMSE."""


def leave_one_out(n_demos: int) -> Iterator[tuple[int, np.ndarray]]:
    """Leave-one-out folds over ``n_demos`` demonstrations.

    Yields
    ------
    held_out : int
        Index of the demonstration left out.
    train : ndarray of int, shape (n_demos - 1,)
        Indices of the demonstrations to train on, in increasing order.
    """
    if isinstance(n_demos, bool) or not isinstance(n_demos, int | np.integer):
        raise TypeError(f"n_demos must be an integer (got {type(n_demos).__name__})")
    if n_demos < 2:
        raise ValueError(f"leave-one-out needs at least 2 demonstrations (got {n_demos})")
    indices = np.arange(n_demos)
    for held_out in range(n_demos):
        yield held_out, indices[indices != held_out]


def trajectory_rmse(
    synthesis: np.ndarray, reference: np.ndarray, n_samples: int = SCORE_SAMPLES
) -> float:
    """Root-mean-square point distance after resampling both to ``n_samples``.

    Parameters
    ----------
    synthesis, reference : array of shape (n_frames, n_dims)
        Two trajectories of one point, any lengths; both are resampled in
        normalised time to ``n_samples`` frames (:func:`parametric_hmm.resample`,
        a cubic spline through the frames).
    n_samples : int, default 1000

    Returns
    -------
    float
        ``sqrt(mean_t ||synthesis_t - reference_t||^2)``, in the units of
        the data.
    """
    a = _as_trajectory(synthesis, "synthesis")
    b = _as_trajectory(reference, "reference")
    if a.shape[1] != b.shape[1]:
        raise ValueError(
            f"synthesis and reference must have the same dimension (got {a.shape[1]} "
            f"and {b.shape[1]})"
        )
    difference = resample(a, n_samples) - resample(b, n_samples)
    return float(np.sqrt(np.mean(np.sum(difference**2, axis=1))))


def dtw_error(synthesis: np.ndarray, reference: np.ndarray) -> float:
    """DTW-aligned synthesis error of docs/design.md section 1.6 for one point."""
    return synthesis_error(synthesis, reference, n_points=1, trim=0.1).rms


def _groups(movement_set) -> dict[str, np.ndarray]:
    """Indices of the sequences of each label, labels in order of first appearance."""
    labels = np.asarray(movement_set.labels)
    return {str(label): np.flatnonzero(labels == label) for label in dict.fromkeys(labels)}


def _as_trajectory(x, name: str) -> np.ndarray:
    array = np.asarray(x, dtype=float)
    if array.ndim != 2 or len(array) < 2:
        raise ValueError(f"{name} must have shape (n_frames >= 2, n_dims) (got {array.shape})")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array
