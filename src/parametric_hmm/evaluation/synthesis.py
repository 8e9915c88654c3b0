"""The synthesis error of the paper's eq. 3 and the reference it is measured against.

:func:`synthesis_error` compares a synthesized movement with a reference
after time warping; :func:`average_movement` averages repetitions into that
reference (docs/design.md §1.6).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .._validation import check_frames
from ..hmm.model import LeftRightHMM
from ..preprocessing.resampling import resample
from ._checks import check_integer, check_same_dims
from .warping import dtw

__all__ = ["SynthesisError", "average_movement", "synthesis_error"]


class SynthesisError(NamedTuple):
    """Result of :func:`synthesis_error`.

    Parameters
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


def _point_layout(n_dims: int, n_points, point_dim) -> tuple[int, int]:
    """Return ``(n_points, point_dim)`` for frames of ``n_dims`` stacked coordinates."""
    if n_points is None and point_dim is None:
        point_dim = 3
    if point_dim is not None:
        point_dim = check_integer(point_dim, "point_dim", minimum=1)
        if n_dims % point_dim:
            raise ValueError(
                f"frames of {n_dims} coordinates cannot be split into points of "
                f"point_dim={point_dim} coordinates; pass the right point_dim "
                f"(3 for 3-D markers, 2 for planar data)"
            )
        if n_points is not None and check_integer(n_points, "n_points", minimum=1) != (
            n_dims // point_dim
        ):
            raise ValueError(
                f"n_points={n_points} with point_dim={point_dim} needs frames of "
                f"{n_points * point_dim} coordinates (got {n_dims})"
            )
        return n_dims // point_dim, point_dim
    n_points = check_integer(n_points, "n_points", minimum=1)
    if n_dims % n_points:
        raise ValueError(
            f"frames of {n_dims} coordinates cannot hold n_points={n_points} points "
            f"of equal dimension"
        )
    return n_points, n_dims // n_points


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
    check_same_dims(synth, reference, "synth and reference")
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
    n_states = check_integer(n_states, "n_states", minimum=2)
    if n_frames is None:
        n_frames = round(np.mean([len(x) for x in repetitions]))
    n_frames = check_integer(n_frames, "n_frames", minimum=2)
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
        check_same_dims(repetitions[0], x, f"sequences[0] and sequences[{k}]")
        if x.shape[0] < 2:
            raise ValueError(f"sequences[{k}] has {x.shape[0]} frame; it needs at least 2")
    return repetitions
