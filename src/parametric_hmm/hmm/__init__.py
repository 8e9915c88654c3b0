"""The base model: a left-right HMM with bounded state durations, and its exact gradient."""

from ..exceptions import ConvergenceWarning
from .gradient import ScoreGradient
from .model import LeftRightHMM

__all__ = ["ConvergenceWarning", "LeftRightHMM", "ScoreGradient"]
