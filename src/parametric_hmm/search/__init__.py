"""The setting search: maximising a likelihood over an exemplar layout (docs/design.md §2.4)."""

from .box import box_search
from .setting_search import SEARCHES, Objective, SettingEstimate, WeightModel, estimate_setting

__all__ = [
    "SEARCHES",
    "Objective",
    "SettingEstimate",
    "WeightModel",
    "box_search",
    "estimate_setting",
]
