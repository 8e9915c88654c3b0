"""ParametricHMM: synchronized exemplar models blended over a continuous setting."""

from ..search.setting_search import ParameterEstimate
from .model import ParametricHMM

__all__ = ["ParameterEstimate", "ParametricHMM"]
