"""Per-frame features of recorded points, fitted without labels (docs/design.md §5.1).

A :class:`FeaturePipeline` of transforms turns a raw recording into the
features a model is trained on: positions relative to a point, scaled by a
body length, grip apertures, directions, speeds, per-person standardisation.
"""

from .feature_transforms import Directions, Distances, FromStart, PersonStandardise, Speeds
from .pipeline import MIN_ADAPT_MOVEMENTS, FeaturePipeline, Stack
from .transforms import BodyScale, Layout, Positions, Relative, Transform

__all__ = [
    "MIN_ADAPT_MOVEMENTS",
    "BodyScale",
    "Directions",
    "Distances",
    "FeaturePipeline",
    "FromStart",
    "Layout",
    "PersonStandardise",
    "Positions",
    "Relative",
    "Speeds",
    "Stack",
    "Transform",
]
