"""What every exemplar layout returns: the blend at one setting, and the out-of-range error.

The layouts (:mod:`parametric_hmm.layouts.grid`, :mod:`parametric_hmm.layouts.scattered`,
:mod:`parametric_hmm.layouts.linear`) share these.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Interpolation", "check_point"]


class Interpolation(NamedTuple):
    """Blend of exemplars for one setting."""

    indices: np.ndarray
    """(m,) int: exemplars taking part."""
    weights: np.ndarray
    """(m,): their weights, summing to one (negative when extrapolating)."""
    jacobian: np.ndarray
    """(m, d): derivative of each weight with respect to the setting p."""
    setting: np.ndarray
    """(d,): the setting used (differs from the query only after clipping)."""


def check_point(p, n_dims):
    """The query setting as a finite (d,) float array, or a ValueError that says why."""
    p = np.atleast_1d(np.asarray(p, dtype=float))
    if p.shape != (n_dims,):
        raise ValueError(f"the setting must have {n_dims} coordinates, got shape {p.shape}.")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"the setting must be finite, got {p.tolist()}.")
    return p
