"""ParametricHMM: synchronized exemplar models blended over a continuous setting."""

from ..search.setting_search import SettingEstimate
from .model import ParametricHMM

__all__ = ["ParametricHMM", "SettingEstimate"]
