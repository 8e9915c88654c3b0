"""Exemplar layouts: where the demonstrated settings lie, and their blend weights.

A layout turns a query setting ``p`` (task-space units, e.g. metres on the
table) into the exemplars to blend, their weights, and the derivative of the
weights with respect to ``p`` for gradient-based recognition
(docs/design.md §1.3). Every layout has the same small interface:
``interpolate(p, clip=False) -> Interpolation``, ``corners()``, ``bounds``,
``n_dims``.

:class:`RectilinearGrid`
    Exemplars on a (possibly distorted) n_1 x ... x n_d grid, d = 1..3,
    multilinear weights in cell coordinates found by Newton's method.
:class:`ScatteredLayout`
    Settings that form no grid: Delaunay simplices, barycentric weights.
:class:`LinearLayout`
    Every exemplar, by the weights of an affine (optionally ridge-penalised)
    least-squares fit; :func:`loo_ridge` chooses the penalty.

:func:`make_layout` picks one. Beyond the allowed extrapolation a layout
raises :class:`~parametric_hmm.OutOfRangeError`.
"""

from ..exceptions import OutOfRangeError
from .base import Interpolation
from .choice import LAYOUTS, make_layout
from .grid import RectilinearGrid, multilinear_weights
from .linear import RIDGE_CANDIDATES, LinearLayout, loo_ridge
from .scattered import ScatteredLayout

__all__ = [
    "LAYOUTS",
    "RIDGE_CANDIDATES",
    "Interpolation",
    "LinearLayout",
    "OutOfRangeError",
    "RectilinearGrid",
    "ScatteredLayout",
    "loo_ridge",
    "make_layout",
    "multilinear_weights",
]
