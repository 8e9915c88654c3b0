"""Checks of a ParametricHMM's hyperparameters and settings, before any training is spent."""

from __future__ import annotations

import warnings

import numpy as np

from .._validation import check_count, check_nonnegative
from ..layouts.choice import LAYOUTS
from .exemplars import EXEMPLAR_SETS

__all__ = ["check_exemplars_keyword", "check_hyperparameters", "check_ridge", "check_settings"]


def check_hyperparameters(model) -> None:
    """Raise a clear ValueError for a bad hyperparameter of a ParametricHMM."""
    low, high = model.base_model().duration_bounds()
    if model.n_samples is not None:
        shortest, longest = int(low.sum()), int(high.sum())
        if not isinstance(model.n_samples, (int, np.integer)) or not (
            shortest <= model.n_samples <= longest
        ):
            raise ValueError(
                f"n_samples must be None or an integer the model can produce "
                f"({shortest}..{longest} frames for {model.n_states} states x "
                f"{model.min_duration}..{model.max_duration}), got {model.n_samples!r}."
            )
    check_count(model.local_iter, "local_iter", minimum=0)
    if not 0.0 <= model.covariance_shrinkage <= 1.0:
        raise ValueError(
            f"covariance_shrinkage must lie in [0, 1], got {model.covariance_shrinkage!r}."
        )
    if model.layout not in LAYOUTS:
        raise ValueError(f"layout must be one of {LAYOUTS}, got {model.layout!r}.")
    if check_ridge(model.ridge) != 0 and model.layout != "linear":
        raise ValueError(
            f"ridge={model.ridge!r} penalises the slope of the linear layout, but "
            f"layout={model.layout!r}: pass layout='linear' to use it, or leave ridge at 0."
        )
    if not model.extrapolation >= 0:
        raise ValueError(f"extrapolation must be >= 0, got {model.extrapolation!r}.")
    if not 0.0 <= model.duration_floor < 1.0:
        raise ValueError(f"duration_floor must lie in [0, 1), got {model.duration_floor!r}.")
    if not model.setting_tol >= 0:
        raise ValueError(f"setting_tol must be >= 0, got {model.setting_tol!r}.")


def check_ridge(ridge):
    """``ridge`` as ``"loo"`` or a float >= 0, or a ValueError saying what it may be."""
    if isinstance(ridge, str) and ridge == "loo":
        return "loo"
    return check_nonnegative(ridge, "ridge", alternative="'loo'")


def check_settings(settings, n_sequences: int) -> np.ndarray:
    """One finite setting of 1 to 3 coordinates per sequence, as an (n_sequences, d) array."""
    settings = np.asarray(settings, dtype=float)
    if settings.ndim == 1:
        settings = settings[:, None]
    if settings.ndim != 2 or settings.shape[0] != n_sequences:
        raise ValueError(
            f"settings must have shape ({n_sequences}, d): one setting per sequence, "
            f"got {settings.shape}."
        )
    if settings.shape[1] not in (1, 2, 3):
        raise ValueError(f"settings must have 1 to 3 coordinates, got {settings.shape[1]}.")
    if not np.all(np.isfinite(settings)):
        raise ValueError("settings contain NaN or infinite values.")
    return settings


def check_exemplars_keyword(exemplars: str, layout: str | None) -> str:
    """``exemplars``, or the deprecated ``layout="full"|"corners"`` keyword translated."""
    if layout is not None:
        warnings.warn(
            "layout='full'|'corners' is deprecated: use exemplars='all'|'corners' "
            "(the layout is the hyperparameter that says how exemplars are blended).",
            DeprecationWarning,
            stacklevel=3,
        )
        if layout not in ("full", "corners"):
            raise ValueError(f"layout must be 'full' or 'corners', got {layout!r}.")
        exemplars = "all" if layout == "full" else "corners"
    if exemplars not in EXEMPLAR_SETS:
        raise ValueError(f"exemplars must be 'all' or 'corners', got {exemplars!r}.")
    return exemplars
