"""Exemplar settings at arbitrary positions: Delaunay barycentric interpolation.

Linear functions of the setting are reproduced exactly; slightly outside
the convex hull the nearest simplex extrapolates while no barycentric weight
falls below ``-extrapolation`` (docs/design.md §1.3).
"""

from __future__ import annotations

import numpy as np

from ..exceptions import OutOfRangeError
from .base import Interpolation, check_point

__all__ = ["ScatteredLayout"]


class ScatteredLayout:
    """Exemplar settings at arbitrary positions: Delaunay barycentric interpolation.

    Parameters
    ----------
    settings : array of shape (n_exemplars, d), d in 2..3
    extrapolation : float
        Outside the convex hull the nearest simplex extrapolates linearly
        while no barycentric weight falls below ``-extrapolation``.
    """

    def __init__(self, settings, *, extrapolation=0.1):
        from scipy.spatial import Delaunay, QhullError

        settings = np.array(settings, dtype=float)
        if settings.ndim != 2 or settings.shape[1] not in (2, 3):
            raise ValueError(
                f"scattered settings must have shape (n_exemplars, 2 or 3), got {settings.shape}; "
                "1-D settings always form a grid."
            )
        if len(settings) < settings.shape[1] + 1:
            raise ValueError(
                f"{len(settings)} exemplars cannot span a {settings.shape[1]}-D setting space; "
                f"give at least {settings.shape[1] + 1}."
            )
        try:
            self._triangulation = Delaunay(settings)
        except QhullError as error:
            raise ValueError(
                "the settings are degenerate (collinear or coplanar): drop a constant "
                "direction from the settings."
            ) from error
        self.settings = settings
        self.extrapolation = float(extrapolation)
        self._vertex_exemplar = np.arange(len(settings))
        # Nearly collinear (coplanar) settings give sliver simplices whose
        # barycentric transform is NaN or meaningless: they are never used.
        points = self._triangulation.points[self._triangulation.simplices]  # (S, d+1, d)
        volumes = np.abs(np.linalg.det(points[:, 1:] - points[:, :1]))
        transform_ok = np.all(np.isfinite(self._triangulation.transform), axis=(1, 2))
        box = np.prod(np.ptp(settings, axis=0))
        self._usable = transform_ok & (volumes > 1e-9 * box)
        if not self._usable.any():
            raise ValueError(
                "the settings are degenerate (collinear or coplanar): drop a constant "
                "direction from the settings."
            )

    @property
    def n_dims(self):
        return self.settings.shape[1]

    @property
    def simplices(self):
        """(n_simplices, d + 1) exemplar indices of every Delaunay simplex."""
        return self._vertex_exemplar[self._triangulation.simplices]

    def _barycentric(self, simplex, p):
        transform = self._triangulation.transform[simplex]
        partial = transform[:-1] @ (p - transform[-1])
        weights = np.append(partial, 1.0 - partial.sum())
        gradient = np.vstack([transform[:-1], -transform[:-1].sum(axis=0)])
        return weights, gradient

    def interpolate(self, p, *, clip=False):
        """Exemplar weights at setting p, with d weight / d p."""
        p = check_point(p, self.n_dims)
        simplex = int(self._triangulation.find_simplex(p))
        if simplex < 0 or not self._usable[simplex]:
            candidates = [
                (self._barycentric(s, p)[0].min(), s) for s in np.flatnonzero(self._usable)
            ]
            lowest, simplex = max(candidates)
            if lowest < -self.extrapolation:
                if not clip:
                    raise OutOfRangeError(self._range_message(p))
                p = self._clip(simplex, p)
        weights, gradient = self._barycentric(simplex, p)
        return Interpolation(self.simplices[simplex].copy(), weights, gradient, p)

    def _clip(self, simplex, p):
        """Move p toward the simplex centroid until no weight is below -eps."""
        weights, _ = self._barycentric(simplex, p)
        centroid = self.settings[self.simplices[simplex]].mean(axis=0)
        centroid_weight = 1.0 / (self.n_dims + 1)
        # Weights are affine along the segment: w(s) = w(p) + s (centroid_w - w(p)).
        low = weights < -self.extrapolation
        s = np.max((-self.extrapolation - weights[low]) / (centroid_weight - weights[low]))
        return p + s * (centroid - p)

    def corners(self):
        """The coarse layout on the vertices of the convex hull."""
        vertices = np.unique(self._triangulation.convex_hull)
        coarse = ScatteredLayout(self.settings[vertices], extrapolation=self.extrapolation)
        coarse._vertex_exemplar = vertices
        coarse.settings = self.settings
        return coarse

    def _range_message(self, p):
        low, high = self.settings.min(axis=0), self.settings.max(axis=0)
        return (
            f"setting {np.round(p, 6).tolist()} lies outside the model's range: the "
            f"{len(self.settings)} scattered exemplars span {np.round(low, 6).tolist()} to "
            f"{np.round(high, 6).tolist()} and extrapolation is allowed while no barycentric "
            f"weight falls below -{self.extrapolation:g}; pass clip=True to use the nearest "
            "allowed setting."
        )
