"""A continuous tracker session: many simulated movements separated by rest.

The input that :class:`parametric_hmm.StreamingRecognizer` is built for: a
person at the table performs one movement after another, resting with the
arm hanging in between, seen by a noisy body tracker that sometimes drops
frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .simulator import KINDS, TABLE_REGION, simulate_table_top

__all__ = ["SessionMovement", "SessionRecording", "simulate_session"]


class SessionMovement(NamedTuple):
    """Ground truth of one movement in a session.

    Parameters
    ----------
    label : str
        The movement type.
    setting : ndarray of shape (2,)
        The table-top target, metres.
    start_frame, end_frame : int
        First and last frame of the movement (inclusive).
    """

    label: str
    setting: np.ndarray
    """(2,) table-top target, metres."""
    start_frame: int
    end_frame: int
    """Last frame of the movement (inclusive)."""


class SessionRecording(NamedTuple):
    """A simulated tracker stream and the ground truth of the movements in it.

    Parameters
    ----------
    frames : ndarray of shape (n_frames, 21)
        The stream, metres; NaN rows are dropped frames.
    movements : list of SessionMovement
        The movements, in order.
    rate : float
        Frame rate, Hz.
    """

    frames: np.ndarray
    """(n_frames, 21) the stream, metres; NaN rows are dropped frames."""
    movements: list
    """SessionMovement per movement, in order."""
    rate: float
    """Frame rate, Hz."""


def simulate_session(
    n_movements: int = 30,
    *,
    kinds: Sequence[str] = KINDS,
    tracker_noise: float = 0.03,
    drop_rate: float = 0.02,
    rest: tuple[float, float] = (0.8, 1.6),
    rate: float = 60.0,
    seed: int = 0,
) -> SessionRecording:
    """Simulate a session of movements at random table positions.

    Parameters
    ----------
    n_movements : int
    kinds : sequence of str
        Movement types drawn uniformly (``"point"``, ``"grasp"``).
    tracker_noise : float
        Standard deviation of i.i.d. Gaussian noise on every coordinate, metres.
    drop_rate : float
        Probability that a frame is dropped (a NaN row).
    rest : (float, float)
        Range of the rest time between movements, seconds; the arm moves
        from one movement's final pose to the next one's start pose during it.
    rate : float
        Frame rate, Hz.
    seed : int

    Returns
    -------
    SessionRecording
    """
    if n_movements < 1:
        raise ValueError(f"n_movements must be at least 1, got {n_movements!r}.")
    if not 0 <= drop_rate < 1:
        raise ValueError(f"drop_rate must lie in [0, 1), got {drop_rate!r}.")
    if not tracker_noise >= 0:
        raise ValueError(f"tracker_noise must be >= 0 metres, got {tracker_noise!r}.")
    rng = np.random.default_rng(seed)
    x_min, x_max, y_min, y_max = TABLE_REGION
    pieces, movements = [], []
    position = 0
    previous_end = None
    for _ in range(n_movements):
        label = str(kinds[rng.integers(len(kinds))])
        target = rng.uniform([x_min, y_min], [x_max, y_max])
        movement = simulate_table_top(label, [target], seed=int(rng.integers(2**31)), rate=rate)
        X = movement.sequences[0]
        n_rest = round(rng.uniform(*rest) * rate)
        start_pose = X[0] if previous_end is None else previous_end
        blend = np.linspace(0.0, 1.0, n_rest)[:, None]
        pieces.append((1 - blend) * start_pose + blend * X[0])
        position += n_rest
        pieces.append(X)
        movements.append(SessionMovement(label, target, position, position + len(X) - 1))
        position += len(X)
        previous_end = X[-1]
    pieces.append(np.repeat(previous_end[None], round(rest[1] * rate), axis=0))
    frames = np.concatenate(pieces)
    frames = frames + rng.normal(0.0, tracker_noise, frames.shape)
    frames[rng.random(len(frames)) < drop_rate] = np.nan
    return SessionRecording(frames, movements, float(rate))
