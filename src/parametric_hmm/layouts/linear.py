"""All exemplars blended by the weights of an affine least-squares fit, optionally ridge-penalised.

:class:`LinearLayout` regresses instead of interpolating; :func:`loo_ridge`
chooses the slope penalty by exact leave-one-out residuals.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import OutOfRangeError
from .base import Interpolation, check_point

__all__ = ["RIDGE_CANDIDATES", "LinearLayout", "loo_ridge"]


class LinearLayout:
    """All exemplars blended by the weights of an affine least-squares fit.

    ``w(p) = X (X^T X)^{-1} [1, p]`` with ``X = [1, p_c]`` (one row per
    exemplar): the weights sum to one and reproduce every affine function
    of the setting exactly, ``sum_c w_c p_c = p``, like barycentric
    weights, but every exemplar takes part. It does not interpolate (an
    exemplar's own model is not returned at its setting): it regresses,
    which averages out the demonstration-to-demonstration scatter that a
    simplex of d + 1 exemplars passes on, and it extrapolates linearly.

    Parameters
    ----------
    settings : array of shape (n_exemplars, d), at least d + 1 affinely independent
    extrapolation : float
        Allowed settings: the bounding box of the exemplars, widened on each
        side by this fraction of its extent.
    ridge : float, default 0
        Ridge penalty on the slope, relative to the settings' spread:
        ``w(p) = 1/n + X_c (X_c^T X_c + ridge * lambda_bar * I)^{-1} (p - p_bar)``,
        ``X_c`` the settings centred on their mean ``p_bar`` and
        ``lambda_bar = trace(X_c^T X_c) / d`` (so the value has no units).
        The weights still sum to one, but affine functions are no longer
        reproduced exactly: the slope is shrunk toward the exemplars' mean,
        which lowers the variance of a regression on few, noisy exemplars
        (:func:`loo_ridge` chooses the amount from the data). ``0`` is the
        plain least-squares fit.
    """

    def __init__(self, settings, *, extrapolation=0.1, ridge=0.0):
        settings = np.array(settings, dtype=float)
        if settings.ndim != 2 or not 1 <= settings.shape[1] <= 3:
            raise ValueError(
                f"settings must have shape (n_exemplars, d), d in 1..3, got {settings.shape}."
            )
        design = np.column_stack([np.ones(len(settings)), settings])
        q, r = np.linalg.qr(design)
        if (
            len(settings) <= settings.shape[1]
            or np.min(np.abs(np.diag(r))) < 1e-10 * np.abs(r).max()
        ):
            raise ValueError(
                "a linear layout needs at least d + 1 settings that do not all lie on one "
                "line (plane); drop a constant direction from the settings."
            )
        if not ridge >= 0:
            raise ValueError(f"ridge must be >= 0, got {ridge!r}.")
        if ridge == 0:
            # A = X (X^T X)^{-1} = Q R^{-T}, by a triangular solve.
            self._hat = np.linalg.solve(r, q.T).T  # (n_exemplars, d + 1)
        else:
            self._hat = _ridge_hat(settings, ridge)
        self.ridge = float(ridge)
        self.settings = settings
        self.extrapolation = float(extrapolation)
        extent = np.ptp(settings, axis=0)
        self._lower = settings.min(axis=0) - self.extrapolation * extent
        self._upper = settings.max(axis=0) + self.extrapolation * extent

    @property
    def n_dims(self):
        return self.settings.shape[1]

    def interpolate(self, p, *, clip=False):
        """Exemplar weights at setting p, with d weight / d p (constant)."""
        p = check_point(p, self.n_dims)
        if np.any(p < self._lower) or np.any(p > self._upper):
            if not clip:
                raise OutOfRangeError(
                    f"setting {np.round(p, 6).tolist()} lies outside the model's range "
                    f"{np.round(self._lower, 6).tolist()} to {np.round(self._upper, 6).tolist()} "
                    f"(the exemplars' bounding box widened by {self.extrapolation:g} of its "
                    "extent); pass clip=True to use the nearest allowed setting."
                )
            p = np.clip(p, self._lower, self._upper)
        weights = self._hat @ np.concatenate([[1.0], p])
        return Interpolation(np.arange(len(self.settings)), weights, self._hat[:, 1:].copy(), p)

    def corners(self):
        """The layout itself: a linear blend has no coarser view."""
        return self


def _ridge_hat(settings, ridge):
    """``A`` with ``w(p) = A [1, p]`` for the ridge-penalised affine fit (see LinearLayout)."""
    centre = settings.mean(axis=0)
    centred = settings - centre
    scatter = centred.T @ centred
    penalty = ridge * np.trace(scatter) / len(scatter)
    slope = np.linalg.solve(scatter + penalty * np.eye(len(scatter)), centred.T).T  # (n, d)
    # w(p) = 1/n + slope (p - centre) = [1/n - slope centre, slope] [1, p]
    return np.column_stack([1.0 / len(settings) - slope @ centre, slope])


RIDGE_CANDIDATES = (0.0, *np.geomspace(1e-3, 1e3, 25).tolist())
"""Relative ridge penalties :func:`loo_ridge` chooses among by default (0 and 1e-3..1e3)."""


def loo_ridge(settings, responses, candidates=RIDGE_CANDIDATES):
    """The ridge penalty of :class:`LinearLayout` with the least leave-one-out error.

    Every exemplar's responses (e.g. its state means, flattened) are predicted
    from the other exemplars' by the ridge-penalised affine fit; the
    candidate with the smallest sum of squared leave-one-out residuals
    (exactly ``r_i / (1 - H_ii)`` of the hat matrix ``H``, no refits: the
    left-out fits keep the full set's absolute penalty) wins.
    A slope that the exemplars' scatter cannot support is shrunk toward their
    mean, by as much as held-out exemplars say.

    Parameters
    ----------
    settings : array of shape (n_exemplars, d)
    responses : array of shape (n_exemplars, ...)
    candidates : sequence of float >= 0

    Returns
    -------
    float
        The first candidate with the least leave-one-out error.
    """
    settings = np.asarray(settings, dtype=float)
    responses = np.reshape(np.asarray(responses, dtype=float), (len(settings), -1))
    design = np.column_stack([np.ones(len(settings)), settings])
    best, best_error = None, np.inf
    for ridge in candidates:
        if ridge == 0:
            hat = design @ np.linalg.pinv(design)
        else:
            hat = design @ _ridge_hat(settings, ridge).T
        leverage = np.diag(hat)
        if np.any(leverage >= 1.0 - 1e-9):
            continue  # an exemplar the others cannot predict at all
        residuals = (responses - hat @ responses) / (1.0 - leverage)[:, None]
        error = float(np.sum(residuals**2))
        if error < best_error:
            best, best_error = float(ridge), error
    if best is None:
        raise ValueError("every exemplar is predicted only by itself: no ridge penalty works.")
    return best
