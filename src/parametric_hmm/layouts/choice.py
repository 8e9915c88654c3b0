"""Choosing the exemplar layout for a set of settings."""

from __future__ import annotations

import numpy as np

from .grid import RectilinearGrid
from .linear import LinearLayout
from .scattered import ScatteredLayout

__all__ = ["LAYOUTS", "make_layout"]

LAYOUTS = ("auto", "grid", "scattered", "linear")


def make_layout(settings, layout="auto", *, extrapolation=0.1, ridge=0.0):
    """Build the layout of exemplar settings.

    Parameters
    ----------
    settings : array of shape (n_exemplars, d)
    layout : {"auto", "grid", "scattered", "linear"}
        ``"auto"`` uses a grid when the settings form one, scattered otherwise;
        ``"linear"`` is the affine least-squares blend of :class:`LinearLayout`.
    extrapolation : float
    ridge : float, default 0
        Slope penalty of :class:`LinearLayout` (relative, no units); only
        ``layout="linear"`` has one.
    """
    if layout not in ("auto", "grid", "scattered", "linear"):
        raise ValueError(f"layout must be 'auto', 'grid', 'scattered' or 'linear', got {layout!r}.")
    if layout == "linear":
        return LinearLayout(settings, extrapolation=extrapolation, ridge=ridge)
    if ridge != 0:
        raise ValueError(
            f"ridge={ridge!r} penalises the slope of the linear layout; layout={layout!r} has "
            "none: pass layout='linear' or ridge=0."
        )
    settings = np.asarray(settings, dtype=float)
    if layout == "grid" or (layout == "auto" and settings.shape[1] == 1):
        return RectilinearGrid(settings, extrapolation=extrapolation)
    if layout == "scattered":
        return ScatteredLayout(settings, extrapolation=extrapolation)
    try:
        return RectilinearGrid(settings, extrapolation=extrapolation)
    except ValueError:
        return ScatteredLayout(settings, extrapolation=extrapolation)
