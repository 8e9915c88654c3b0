"""Preparing frames for models and data alike: resampling, gap filling, setting groups."""

from .gaps import fill_frames, fill_gaps, missing_frames
from .resampling import center_on, resample, trim_rest
from .settings import SettingGroups, group_settings

__all__ = [
    "SettingGroups",
    "center_on",
    "fill_frames",
    "fill_gaps",
    "group_settings",
    "missing_frames",
    "resample",
    "trim_rest",
]
