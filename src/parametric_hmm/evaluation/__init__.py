"""The paper's metrics: DTW, synthesis error, position error, classification rates."""

from .classification import ConfusionMatrix, classification_rate, confusion_matrix, position_error
from .synthesis import SynthesisError, average_movement, synthesis_error
from .warping import DTWResult, dtw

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
