"""Demonstrations to the robot at a raster, and the exemplar-blending baseline."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from parametric_hmm._validation import check_count
from parametric_hmm.datasets import resample
from parametric_hmm.experiments.robot.frames import RATE, as_positions, check_kind
from parametric_hmm.experiments.robot.paths import (
    PLANS,
    DemonstrationVariability,
    home_position,
    solve_plan,
)
from parametric_hmm.experiments.robot.world import PandaWorld


@dataclass(frozen=True)
class Demonstrations:
    """Joint-space demonstrations of one movement type at a raster of table positions.

    Attributes
    ----------
    kind : str
        Movement type, ``"grasp"`` or ``"point"``.
    sequences : list of ndarray of shape (n_frames_k, 8)
        Joint angles (radians) and finger opening (metres) per repetition.
    settings : ndarray of shape (n_sequences, 2)
        The table position each repetition actually went to (nominal target
        plus the demonstrator's scatter), robot frame, metres.
    exemplar : ndarray of shape (n_sequences,), int
        Index into ``raster`` of each repetition's nominal target.
    raster : ndarray of shape (n_positions, 2)
        The nominal targets, robot frame, metres.
    rate : float
        Frame rate, Hz.
    """

    kind: str
    sequences: list
    settings: np.ndarray
    exemplar: np.ndarray
    raster: np.ndarray
    rate: float


def record_demonstrations(
    kinematics: PandaWorld,
    kind: str,
    raster,
    *,
    repetitions: int = 10,
    seed: int = 0,
    rate: float = RATE,
    variability: DemonstrationVariability | None = None,
    progress: bool = False,
) -> Demonstrations:
    """Demonstrate a movement to the robot at every position of a raster.

    Each repetition follows a slightly curved minimum-jerk hand path with its
    own timing, curvature and end-point scatter (:class:`DemonstrationVariability`); the
    joint trajectory is the simulator's inverse kinematics along it.

    Parameters
    ----------
    kinematics : PandaWorld
        A world used only for inverse kinematics.
    kind : {"grasp", "point"}
        Movement type.
    raster : array-like of shape (n_positions, 2)
        Nominal table positions, robot frame, metres.
    repetitions : int, default 10
        Repetitions per position (the paper's protocol has 10).
    seed : int, default 0
        Seed of the variability.
    rate : float, default RATE
        Frame rate, Hz.
    variability : DemonstrationVariability, optional
        Defaults to ``DemonstrationVariability()``.
    progress : bool, default False
        Show a progress bar.

    Returns
    -------
    Demonstrations
    """
    from tqdm.auto import tqdm

    check_kind(kind)
    raster = as_positions(raster, "raster")
    check_count(repetitions, "repetitions")
    variability = DemonstrationVariability() if variability is None else variability
    rng = np.random.default_rng(seed)
    start = home_position(kinematics)
    sequences, parameters, exemplar = [], [], []
    jobs = [(i, r) for i in range(len(raster)) for r in range(repetitions)]
    for i, _ in tqdm(jobs, desc=f"demonstrating {kind}", disable=not progress, leave=False):
        target = raster[i] + rng.normal(0.0, variability.endpoint, size=2)
        plan = PLANS[kind](start, target, rate, rng, variability, straight=False)
        sequences.append(solve_plan(kinematics, plan))
        parameters.append(target)
        exemplar.append(i)
    return Demonstrations(
        kind, sequences, np.array(parameters), np.array(exemplar), raster.copy(), float(rate)
    )


# ------------------------------------------------------------------ baseline


class ExemplarBlend:
    """Baseline: bilinear blending of the exemplars' mean joint trajectories.

    Each exemplar's repetitions are time-normalised to ``n_samples`` frames
    (:func:`~parametric_hmm.resample`, a cubic spline) and averaged; for a
    new table position the four exemplars of the raster cell around it are
    blended with bilinear weights (linear extrapolation outside the raster),
    and so is their duration.

    Parameters
    ----------
    demonstrations : Demonstrations
        Recorded at a rectilinear raster (nominal targets).
    n_samples : int, default 100
        Frames of the time-normalised exemplar means.
    """

    def __init__(self, demonstrations: Demonstrations, *, n_samples: int = 100):
        raster = demonstrations.raster
        self.xs_ = np.unique(raster[:, 0])
        self.ys_ = np.unique(raster[:, 1])
        if len(self.xs_) < 2 or len(self.ys_) < 2 or len(self.xs_) * len(self.ys_) != len(raster):
            raise ValueError(
                "ExemplarBlend needs the demonstrations on a full rectilinear raster of at least "
                f"2x2 positions, got {len(raster)} positions with {len(self.xs_)} distinct x "
                f"and {len(self.ys_)} distinct y"
            )
        self.rate = demonstrations.rate
        n_dims = demonstrations.sequences[0].shape[1]
        self.means_ = np.zeros((len(self.xs_), len(self.ys_), n_samples, n_dims))
        self.durations_ = np.zeros((len(self.xs_), len(self.ys_)))
        for e, (x, y) in enumerate(raster):
            members = [
                s
                for s, k in zip(demonstrations.sequences, demonstrations.exemplar, strict=True)
                if k == e
            ]
            i, j = np.searchsorted(self.xs_, x), np.searchsorted(self.ys_, y)
            self.means_[i, j] = np.mean([resample(s, n_samples) for s in members], axis=0)
            self.durations_[i, j] = np.mean([(len(s) - 1) / self.rate for s in members])

    def synthesize(self, p) -> np.ndarray:
        """Blended trajectory at table position ``p`` (robot frame, metres), shape (n, 8)."""
        p = as_positions(np.reshape(p, (1, 2)), "p")[0]
        i = int(np.clip(np.searchsorted(self.xs_, p[0]) - 1, 0, len(self.xs_) - 2))
        j = int(np.clip(np.searchsorted(self.ys_, p[1]) - 1, 0, len(self.ys_) - 2))
        u = (p[0] - self.xs_[i]) / (self.xs_[i + 1] - self.xs_[i])
        v = (p[1] - self.ys_[j]) / (self.ys_[j + 1] - self.ys_[j])
        weights = {
            (0, 0): (1 - u) * (1 - v),
            (1, 0): u * (1 - v),
            (0, 1): (1 - u) * v,
            (1, 1): u * v,
        }
        mean = sum(w * self.means_[i + a, j + b] for (a, b), w in weights.items())
        duration = sum(w * self.durations_[i + a, j + b] for (a, b), w in weights.items())
        return resample(mean, round(duration * self.rate) + 1)
