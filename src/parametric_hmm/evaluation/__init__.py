"""The paper's metrics: DTW, synthesis error, position error, classification rates."""

from .metrics import (
    ConfusionMatrix,
    DTWResult,
    SynthesisError,
    average_movement,
    classification_rate,
    confusion_matrix,
    dtw,
    position_error,
    synthesis_error,
)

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
