"""Where a movement starts and where its reach ends, from the distance travelled from rest.

Both the offline segmenter of a recorded movement (:func:`reach_span`) and
the live detector of :class:`~parametric_hmm.recognition.streaming.StreamingRecognizer`
measure how far an averaged pose lies from a rest pose, with the tracker
noise an average still holds taken out (:func:`noise_free_distance`), so
centimetres of jitter do not look like motion.

:func:`reach_span` reads a recorded movement that starts at rest: the
movement starts at the first frame whose distance from the first frames has
reached ``onset`` (5 %) of its largest value, and the reach ends at the first
frame that has reached ``end`` (95 %) of it (the hold at the target and any
return come after). With ``window=1`` and ``tracker_noise=0`` it is the exact
clock that the pointing benchmark scores early prediction on.
"""

from __future__ import annotations

import numpy as np

__all__ = ["noise_free_distance", "reach_span"]


def noise_free_distance(squared, n_dims, tracker_noise, n_frames):
    """A distance between averaged poses, with the noise of the averages removed.

    The squared distance between two poses that each average noisy frames
    holds ``n_dims * tracker_noise**2 / n_frames`` of noise on average
    (``n_frames`` the effective number of frames averaged); that is
    subtracted before the square root (and the result floored at 0).

    Parameters
    ----------
    squared : float or array
        Squared distance(s), data units squared.
    n_dims : int
        Coordinates in a pose.
    tracker_noise : float
        Standard deviation of the noise per coordinate, data units.
    n_frames : float or array (> 0)
        Effective number of frames averaged.

    Returns
    -------
    float or array
        Distance(s), data units.
    """
    noise = n_dims * tracker_noise**2 / np.asarray(n_frames, dtype=float)
    distance = np.sqrt(np.maximum(np.asarray(squared, dtype=float) - noise, 0.0))
    return float(distance) if distance.ndim == 0 else distance


def reach_span(X, *, columns=None, onset=0.05, end=0.95, window=5, tracker_noise=0.0):
    """First frame of a recorded movement and the frame where its reach ends.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims)
        A recorded movement that starts at rest, data units; NaN rows
        (dropped frames) are skipped by the averages.
    columns : slice, array of int or None
        The coordinates that move (e.g. a fingertip's three); ``None``: all.
    onset, end : float, 0 < onset < end <= 1
        Fractions of the largest distance from the rest pose.
    window : int
        Frames in the centred moving average of the poses (1: none); the
        rest pose averages the first ``window`` valid frames.
    tracker_noise : float
        Standard deviation of the tracker noise per coordinate, data units
        (0: take distances as they are).

    Returns
    -------
    onset_frame, end_frame : int
        Indices into X, ``onset_frame <= end_frame``; both 0 when nothing moved.

    Raises
    ------
    ValueError
        For a malformed X, bad fractions or window, or fewer than two valid frames.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or len(X) == 0:
        raise ValueError(f"X must have shape (n_frames, n_dims), got {X.shape}.")
    if not 0 < onset < end <= 1:
        raise ValueError(f"need 0 < onset < end <= 1, got onset={onset!r}, end={end!r}.")
    if int(window) != window or window < 1:
        raise ValueError(f"window must be a whole number of frames >= 1, got {window!r}.")
    if not tracker_noise >= 0:
        raise ValueError(f"tracker_noise must be >= 0, got {tracker_noise!r}.")
    points = X if columns is None else X[:, columns]
    valid = np.all(np.isfinite(points), axis=1)
    if valid.sum() < 2:
        raise ValueError(f"a movement needs at least two valid frames, got {int(valid.sum())}.")
    window = int(window)
    values = np.where(valid[:, None], points, 0.0)
    kernel = np.ones(window)
    sums = np.stack([np.convolve(v, kernel, mode="same") for v in values.T], axis=1)
    counts = np.convolve(valid.astype(float), kernel, mode="same")
    averaged = sums / np.maximum(counts, 1.0)[:, None]
    first = np.flatnonzero(valid)[:window]
    rest = points[first].mean(axis=0)
    n_effective = 1.0 / (1.0 / np.maximum(counts, 1.0) + 1.0 / len(first))
    distance = noise_free_distance(
        np.sum((averaged - rest) ** 2, axis=1), points.shape[1], tracker_noise, n_effective
    )
    distance = np.where(counts > 0, distance, 0.0)
    largest = distance.max()
    if largest == 0:
        return 0, 0
    start = int(np.argmax(distance >= onset * largest))
    stop = int(np.argmax(distance >= end * largest))
    return start, max(start, stop)
