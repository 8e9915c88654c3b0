"""The trajectory distribution: a smooth Gaussian over whole movements, conditioned exactly."""

from .conditioning import ConditionedTrajectory, condition, constraints, marginal_std, sample
from .distribution import (
    DEFAULT_PRIOR,
    TrajectoryGaussian,
    TrajectoryPrior,
    frame_states,
    symmetric_roots,
    temporal_correlation,
    trajectory_gaussian,
)
from .minimum_jerk import smoothed_mean

__all__ = [
    "DEFAULT_PRIOR",
    "ConditionedTrajectory",
    "TrajectoryGaussian",
    "TrajectoryPrior",
    "condition",
    "constraints",
    "frame_states",
    "marginal_std",
    "sample",
    "smoothed_mean",
    "symmetric_roots",
    "temporal_correlation",
    "trajectory_gaussian",
]
