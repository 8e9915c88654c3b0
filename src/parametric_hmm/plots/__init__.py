"""Figures. matplotlib is imported inside the functions, never at import time.

Every function draws into the ``ax=`` (one-panel figures) or the empty
``fig=`` it is given, or else builds a :class:`matplotlib.figure.Figure`
directly (no pyplot, so no global state, no backend switched and no display
needed), and returns the Figure it drew on; save it with
``figure.savefig(path)`` or show it in a notebook by leaving it as the
cell's value.
"""

from .data import plot_movements
from .evaluation import (
    plot_loglik_surface,
    plot_noise_curves,
    plot_raster_maps,
    plot_synthesized_vs_recorded,
)
from .models import plot_state_gaussians, plot_synthesis, plot_trajectory_distribution

__all__ = [
    "plot_loglik_surface",
    "plot_movements",
    "plot_noise_curves",
    "plot_raster_maps",
    "plot_state_gaussians",
    "plot_synthesis",
    "plot_synthesized_vs_recorded",
    "plot_trajectory_distribution",
]
