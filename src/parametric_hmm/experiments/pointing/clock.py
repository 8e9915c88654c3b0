"""The scoring clock of early prediction: where a pointing movement starts and ends.

The clock is fixed and separate from every method: onset is the first frame
where the fingertip has covered 5 % of its largest displacement from the
trial's first frame, end the first frame where it has covered 95 %
(:func:`~parametric_hmm.recognition.segmentation.reach_span` without
smoothing). A fraction f of the movement cuts the trial at frame
``onset + floor(f * (end - onset))``; a method is given the frames up to and
including the cut, and nothing else. :func:`angle_at_eye` scores a
prediction by the angle, seen from the eye at the cut frame, between it and
the true target.
"""

from __future__ import annotations

import numpy as np

from parametric_hmm.recognition.segmentation import reach_span

__all__ = ["MOVEMENT_FRACTIONS", "angle_at_eye", "cut_frame", "movement_clock"]

MOVEMENT_FRACTIONS: tuple[float, ...] = (0.2, 0.4, 0.5, 0.6, 0.8, 1.0)
"""Fractions of the movement (onset to end) at which early prediction is scored."""


def movement_clock(X, finger):
    """Onset and end frame of a pointing trial.

    Parameters
    ----------
    X : array of shape (n_frames, n_dims), metres
    finger : slice
        The fingertip's three columns.

    Returns
    -------
    onset, end : int
    """
    return reach_span(X, columns=finger, onset=0.05, end=0.95, window=1, tracker_noise=0.0)


def cut_frame(onset, end, fraction):
    """Index of the last frame given to a method at ``fraction`` of the movement."""
    if not 0 <= fraction <= 1:
        raise ValueError(f"fraction must lie in [0, 1], got {fraction!r}.")
    return int(onset + np.floor(fraction * (end - onset) + 1e-9))


def angle_at_eye(eyes, predicted, truth):
    """Angles at the eyes between predicted and true targets, degrees.

    Parameters
    ----------
    eyes, predicted, truth : arrays of shape (n, 3), metres

    Returns
    -------
    array of shape (n,)
    """
    a = np.asarray(predicted, dtype=float) - eyes
    b = np.asarray(truth, dtype=float) - eyes
    cosines = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cosines, -1.0, 1.0)))
