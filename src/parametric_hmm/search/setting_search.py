"""Setting search: the maximiser of a log-likelihood over an exemplar layout.

The search knows nothing of HMMs. It works on an *objective*, a function of
an :class:`~parametric_hmm.layouts.grid.Interpolation` (the exemplars blended at a
setting, their weights and the weights' Jacobian) that returns the
log-likelihood there and its gradient with respect to the blend weights and,
on request, a :class:`WeightModel`: a quadratic model of the log-likelihood
in the weights of *all* exemplars (for an HMM, the Gauss-Newton model of one
posterior pass). The chain rule through the layout's Jacobian gives the
gradient in setting (or grid) coordinates.
:meth:`ParametricHMM.estimate` supplies the objective.

Three strategies (``search=``):

``"gauss-newton"`` (grids; the default)
    Start at the maximum of an initial weight model on a raster of the
    whole grid (the caller's alignment-free model), then take Gauss-Newton
    steps: each evaluation's weight model, first-order corrected to the
    exact gradient and with a secant (BFGS) correction of its curvature,
    is maximised over the current cell. The blend is only continuous
    across a cell face (its gradient jumps there), so a cell is left only
    through a face whose one-sided gradients both point across it; a face
    where they meet is a ridge and the maximum lies on it. A step the model
    misjudges (less than three quarters of its predicted gain) hands over to the
    projected BFGS search in the cell.
``"hierarchical"`` (grids)
    The paper's procedure: BFGS on the coarse layout of the outermost
    corners, then on the cells around that estimate, moving the box when the
    optimum lands on its inner edge.
``"best-exemplar"``
    BFGS from the exemplar whose own model scores highest, over the
    cells around it (grids) or the extended bounding box of the settings
    (scattered and linear layouts, which always use this strategy).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .._aliases import deprecated_name
from .._validation import check_count
from ..layouts.grid import RectilinearGrid
from .box import estimate_in_boxes, estimate_scattered
from .gauss_newton import gauss_newton_on_grid, raster_maximum

__all__ = [
    "SEARCHES",
    "Objective",
    "SettingEstimate",
    "WeightModel",
    "estimate_setting",
]

SEARCHES = ("gauss-newton", "hierarchical", "best-exemplar")


class WeightModel(NamedTuple):
    """A quadratic model ``linear . v - 0.5 v^T quadratic v`` (plus a constant) of the
    log-likelihood in the weights v of all exemplars."""

    linear: np.ndarray
    """(n_exemplars,)"""
    quadratic: np.ndarray
    """(n_exemplars, n_exemplars), symmetric positive semi-definite."""


Objective = Callable[..., tuple]
"""``objective(interp) -> (log_likelihood, d log_likelihood / d interp.weights)``;
``objective(interp, with_model=True)`` adds the :class:`WeightModel` of that evaluation."""


class SettingEstimate(NamedTuple):
    """Result of :func:`estimate_setting` and :meth:`ParametricHMM.estimate`.

    Parameters
    ----------
    setting : ndarray of shape (d,)
        The estimated setting.
    log_likelihood : float
        The maximised log-likelihood, ``log P(X | model_at(setting))``.
    n_evaluations : int
        Objective evaluations (forward-backward passes) spent.
    converged : bool
        Whether the search converged within its budget.
    next_setting : ndarray of shape (d,) or None
        Where the search would have evaluated next when its budget ran out, else
        ``None``: the ``start`` of a call that continues it.
    """

    setting: np.ndarray
    """(d,) the estimated setting."""
    log_likelihood: float
    """The maximised log-likelihood, ``log P(X | model_at(setting))``."""
    n_evaluations: int
    """Objective evaluations (forward-backward passes) spent."""
    converged: bool
    """Whether the search converged within its budget."""
    next_setting: np.ndarray | None = None
    """(d,) where the search would have evaluated next when its budget ran out,
    else ``None``: the ``start`` of a call that continues it."""

    @property
    def parameter(self) -> np.ndarray:
        """Deprecated name of :attr:`setting`."""
        deprecated_name("parameter", "setting")
        return self.setting


class _BudgetSpent(Exception):
    """The search used every evaluation it was allowed."""


class _Counted:
    """The objective, counting evaluations, keeping the best one, within an optional budget."""

    def __init__(self, objective, budget=None):
        self.objective = objective
        self.budget = budget
        self.n_evaluations = 0
        self.best = None  # (log-likelihood, setting) of the best evaluation so far
        self.pending = None  # the setting refused for want of budget

    def _call(self, interp, **options):
        if self.budget is not None and self.n_evaluations >= self.budget:
            self.pending = interp.setting
            raise _BudgetSpent
        self.n_evaluations += 1
        outcome = self.objective(interp, **options)
        if self.best is None or outcome[0] > self.best[0]:
            self.best = (outcome[0], interp.setting)
        return outcome

    def at(self, interp):
        """The negative objective and its gradient in layout coordinates (for box_search)."""
        value, gradient = self._call(interp)
        return -value, -(interp.jacobian.T @ gradient)

    def with_model(self, interp):
        """``(log_likelihood, weight gradient, WeightModel)`` at interp."""
        return self._call(interp, with_model=True)


def estimate_setting(
    objective: Objective,
    layout,
    *,
    search: str = "gauss-newton",
    coarse=None,
    start=None,
    initial_model: WeightModel | None = None,
    max_evaluations: int | None = None,
) -> SettingEstimate:
    """The setting maximising ``objective`` over ``layout``.

    Parameters
    ----------
    objective : Objective
    layout : RectilinearGrid, ScatteredLayout or LinearLayout
    search : {"gauss-newton", "hierarchical", "best-exemplar"}
        The strategy (module docstring); layouts other than grids always
        search from the best exemplar.
    coarse : RectilinearGrid, optional
        For ``"hierarchical"``: the outer-corner layout (``layout.corners()``),
        cached by the caller.
    start : array of shape (d,), optional
        Starting setting; skips the start stage of every strategy.
    initial_model : WeightModel, optional
        For ``"gauss-newton"``: where on the grid to start (its raster
        maximum); without it the search starts at the grid's centre.
    max_evaluations : int, optional
        Stop after this many evaluations with the best setting evaluated
        (``converged=False``) and the one the search would have evaluated
        next (``next_setting``). Started there, the next call continues the
        search: a provisional estimate of a growing prefix spends one pass
        per call this way.

    Returns
    -------
    SettingEstimate
    """
    if search not in SEARCHES:
        raise ValueError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}.")
    if max_evaluations is not None:
        max_evaluations = check_count(max_evaluations, "max_evaluations")
    counted = _Counted(objective, max_evaluations)
    if start is not None:
        start = np.asarray(start, dtype=float)
    try:
        outcome = _search(counted, layout, search, coarse, start, initial_model)
        p, log_likelihood, converged = outcome
    except _BudgetSpent:
        log_likelihood, p = counted.best
        converged = False
    return SettingEstimate(p, log_likelihood, counted.n_evaluations, converged, counted.pending)


def _search(counted, layout, search, coarse, start, initial_model):
    if not isinstance(layout, RectilinearGrid):
        return estimate_scattered(counted, layout, start)
    if search == "gauss-newton":
        if start is not None:
            g = layout.to_grid(start, clip=True)
        elif initial_model is not None:
            g = raster_maximum(layout, initial_model)
        else:
            g = (np.array(layout.shape, dtype=float) - 1) / 2
        g, log_likelihood, converged = gauss_newton_on_grid(counted, layout, g)
        return layout.to_setting(g), log_likelihood, converged
    coarse = layout.corners() if coarse is None else coarse
    return estimate_in_boxes(counted, layout, coarse, start, search == "hierarchical")
