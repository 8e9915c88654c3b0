"""Exemplar layouts: where the demonstrated settings lie, and interpolation weights.

A layout turns a query setting ``p`` (task-space units, e.g. metres on the
table) into the exemplars to blend and their weights, plus the derivative
of the weights with respect to ``p`` for gradient-based recognition.

:class:`RectilinearGrid`
    Exemplars on a (possibly distorted) grid, n_1 x ... x n_d nodes, d = 1..3.
    Weights are multilinear in the cell coordinates ``u`` in [0, 1]^d, and
    ``u`` is found by inverting the cell's multilinear map with Newton's
    method, so measured positions need not be exactly regular (docs/design.md §1.3).
    Grid coordinates ``g = cell index + u`` run from 0 to n_k - 1 per axis.
:class:`ScatteredLayout`
    Settings that form no grid: Delaunay simplices with barycentric weights
    (linear functions of the setting are reproduced exactly).

Both allow slight extrapolation, ``extrapolation`` (eps) of a cell beyond
the outer cells (grid) or barycentric weights down to ``-eps`` (scattered);
further out they raise :class:`OutOfRangeError`, or clip onto the allowed
domain when asked to.
"""

from __future__ import annotations

import functools
import itertools
from typing import NamedTuple

import numpy as np

__all__ = [
    "Interpolation",
    "LinearLayout",
    "OutOfRangeError",
    "RectilinearGrid",
    "ScatteredLayout",
    "loo_ridge",
    "make_layout",
]


class OutOfRangeError(ValueError):
    """The setting lies outside the domain a layout may extrapolate to."""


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


def _check_point(p, n_dims):
    p = np.atleast_1d(np.asarray(p, dtype=float))
    if p.shape != (n_dims,):
        raise ValueError(f"the setting must have {n_dims} coordinates, got shape {p.shape}.")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"the setting must be finite, got {p.tolist()}.")
    return p


def _split_levels(values, n):
    """Cluster 1-D coordinates into n levels at the n - 1 widest gaps.

    Returns the level of every value and the separation quality: the
    narrowest gap between levels over the widest gap within one.
    """
    order = np.argsort(values)
    gaps = np.diff(values[order])
    cuts = np.sort(np.argsort(gaps)[len(gaps) - (n - 1) :]) if n > 1 else np.array([], int)
    label = np.zeros(len(values), dtype=np.int64)
    label[cuts + 1] = 1
    levels = np.empty(len(values), dtype=np.int64)
    levels[order] = np.cumsum(label)
    inside = np.delete(gaps, cuts)
    between = gaps[cuts].min() if n > 1 else np.inf
    return levels, between / max(inside.max(initial=0.0), 1e-12 * max(between, 1.0))


def _factorizations(n, parts):
    """Every way to write n as an ordered product of `parts` factors >= 2."""
    if parts == 1:
        return [(n,)] if n >= 2 else []
    return [
        (f, *rest)
        for f in range(2, n + 1)
        if n % f == 0
        for rest in _factorizations(n // f, parts - 1)
    ]


def _detect_levels(settings):
    """Grid shape and node index of every exemplar, or ValueError if none fits.

    Every factorisation of the number of exemplars into per-axis level
    counts is tried; a candidate must put exactly one exemplar on every
    node, and the one whose levels are best separated (measurement scatter
    far below the spacing) wins.
    """
    n_exemplars, n_dims = settings.shape
    best = None
    for shape in _factorizations(n_exemplars, n_dims):
        splits = [_split_levels(settings[:, k], n) for k, n in enumerate(shape)]
        levels = np.column_stack([split[0] for split in splits])
        if len({tuple(row) for row in levels}) != n_exemplars:
            continue
        quality = min(split[1] for split in splits)
        if best is None or quality > best[0]:
            best = (quality, shape, levels)
    if best is None or best[0] <= 1.0:
        raise ValueError(
            f"the {n_exemplars} settings do not form a complete {n_dims}-D grid (one exemplar "
            "on every node, levels separated by more than the scatter within them); "
            "use layout='scattered'."
        )
    return best[1], best[2]


# --------------------------------------------------------------------------
# Rectilinear grids
# --------------------------------------------------------------------------


def _corner_offsets(n_dims):
    return np.array(list(itertools.product((0, 1), repeat=n_dims)), dtype=np.int64)


@functools.lru_cache(maxsize=4)
def _corner_tables(n_dims):
    """Corner offsets (2^d, d), their signs, and for each axis the other axes."""
    offsets = _corner_offsets(n_dims)
    others = [np.array([j for j in range(n_dims) if j != k], dtype=np.int64) for k in range(n_dims)]
    return offsets == 1, np.where(offsets == 1, 1.0, -1.0), others


def multilinear_weights(u):
    """Weights of the 2^d corners at cell coordinates u, and their derivative.

    Returns
    -------
    weights : array of shape (2^d,)
    gradient : array of shape (2^d, d), d weight / d u
    """
    if len(u) == 2:  # the common case, written out (the search calls it per evaluation)
        a0, a1, b0, b1 = 1.0 - u[0], u[0], 1.0 - u[1], u[1]
        weights = np.array([a0 * b0, a0 * b1, a1 * b0, a1 * b1])
        return weights, np.array([[-b0, -a0], [-b1, a0], [b0, -a1], [b1, a1]])
    upper, signs, others = _corner_tables(len(u))
    factors = np.where(upper, u, 1.0 - u)  # (2^d, d)
    weights = factors.prod(axis=1)
    gradient = np.empty_like(factors)
    for k, rest in enumerate(others):
        gradient[:, k] = signs[:, k] * factors[:, rest].prod(axis=1)
    return weights, gradient


class RectilinearGrid:
    """Exemplar settings on a grid whose nodes may be slightly irregular.

    Parameters
    ----------
    settings : array of shape (n_exemplars, d)
        One setting per exemplar, in any order.
    extrapolation : float
        Allowed extrapolation beyond the outer cells, as a fraction of a cell.

    Raises
    ------
    ValueError
        If the settings do not form a complete grid.
    """

    def __init__(self, settings, *, extrapolation=0.1):
        settings = np.array(settings, dtype=float)
        if settings.ndim != 2 or settings.shape[1] not in (1, 2, 3):
            raise ValueError(
                f"settings must have shape (n_exemplars, d) with d in 1..3, got {settings.shape}."
            )
        extent = np.ptp(settings, axis=0)
        if np.any(extent == 0):
            raise ValueError(
                f"the settings do not vary along axes {np.flatnonzero(extent == 0).tolist()}; "
                "drop constant setting coordinates."
            )
        shape, levels = _detect_levels(settings)
        node_exemplar = np.full(shape, -1, dtype=np.int64)
        for e, index in enumerate(map(tuple, levels)):
            node_exemplar[index] = e
        self.settings = settings
        self.shape = shape
        self.node_exemplar = node_exemplar
        self.nodes = settings[node_exemplar]  # (*shape, d)
        self.extrapolation = float(extrapolation)
        self._offsets = _corner_offsets(settings.shape[1])
        self._rasters = {}
        self._boxes = {}
        self._corners = {}

    @property
    def n_dims(self):
        return len(self.shape)

    @functools.cached_property
    def grid_bounds(self):
        """(lower, upper) grid coordinates of the extended domain, each of shape (d,), read-only."""
        eps = self.extrapolation
        bounds = np.full(self.n_dims, -eps), np.array(self.shape, dtype=float) - 1 + eps
        for bound in bounds:
            bound.setflags(write=False)
        return bounds

    def corners(self):
        """The coarse layout made of the outermost corners only (a 2^d grid)."""
        pick = tuple(np.array([0, n - 1]) for n in self.shape)
        exemplars = self.node_exemplar[np.ix_(*pick)].ravel()
        coarse = RectilinearGrid(self.settings[exemplars], extrapolation=self.extrapolation)
        coarse.node_exemplar = exemplars[coarse.node_exemplar]
        coarse._corners = {}
        coarse.settings = self.settings
        return coarse

    def _cell(self, g):
        # minimum/maximum, not np.clip: a third of the cost on 2-3 element arrays
        return np.minimum(np.maximum(np.floor(g).astype(np.int64), 0), self._last_cell)

    @functools.cached_property
    def _last_cell(self):
        """(d,) int index of the last cell along every axis."""
        return np.array(self.shape, dtype=np.int64) - 2

    def cell_box(self, cell):
        """(lower, upper) grid coordinates of a cell; the outer faces reach the extended bounds."""
        key = tuple(np.asarray(cell).tolist())
        if key not in self._boxes:
            cell = np.array(key, dtype=np.int64)
            lower, upper = self.grid_bounds
            last = np.array(self.shape) - 2
            box = (
                np.where(cell == 0, lower, cell.astype(float)),
                np.where(cell == last, upper, cell + 1.0),
            )
            for bound in box:
                bound.setflags(write=False)
            self._boxes[key] = box
        return self._boxes[key]

    def raster(self, per_cell):
        """A regular raster of the extended domain and every exemplar's weights on it.

        Parameters
        ----------
        per_cell : int
            Raster points per cell and axis.

        Returns
        -------
        points : array of shape (n, d)
            Grid coordinates.
        weights : array of shape (n, n_exemplars)
            :meth:`weight_matrix` of the points (cached per ``per_cell``).
        """
        if per_cell not in self._rasters:
            lower, upper = self.grid_bounds
            axes = [
                np.linspace(lo, hi, round((hi - lo) * per_cell) + 1)
                for lo, hi in zip(lower, upper, strict=True)
            ]
            points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.n_dims)
            self._rasters[per_cell] = points, self.weight_matrix(points)
        return self._rasters[per_cell]

    def weight_matrix(self, g):
        """Dense weights of every exemplar at many grid coordinates.

        Parameters
        ----------
        g : array of shape (n, d)

        Returns
        -------
        array of shape (n, n_exemplars)
        """
        g = np.asarray(g, dtype=float)
        cells = np.clip(np.floor(g).astype(np.int64), 0, np.array(self.shape) - 2)
        upper, _, _ = _corner_tables(self.n_dims)
        u = (g - cells)[:, None, :]  # (n, 1, d)
        weights = np.where(upper[None], u, 1.0 - u).prod(axis=2)  # (n, 2^d)
        corners = cells[:, None, :] + self._offsets[None]  # (n, 2^d, d)
        exemplars = self.node_exemplar[tuple(np.moveaxis(corners, -1, 0))]
        dense = np.zeros((len(g), len(self.settings)))
        np.put_along_axis(dense, exemplars, weights, axis=1)
        return dense

    def _corner_nodes(self, cell):
        """Settings (2^d, d) and exemplars (2^d,) of a cell's corners (cached per cell)."""
        key = tuple(cell.tolist())
        if key not in self._corners:
            index = tuple((np.array(key) + self._offsets).T)
            corners = self.nodes[index], self.node_exemplar[index]
            for array in corners:
                array.setflags(write=False)
            self._corners[key] = corners
        return self._corners[key]

    def to_setting(self, g):
        """Task-space setting at grid coordinates g (the forward multilinear map)."""
        g = np.asarray(g, dtype=float)
        cell = self._cell(g)
        weights, _ = multilinear_weights(g - cell)
        nodes, _ = self._corner_nodes(cell)
        return weights @ nodes

    def at_grid(self, g, cell=None):
        """Interpolation at grid coordinates g; the Jacobian is d weight / d g.

        ``cell`` (d,) int picks the cell whose corners blend (its multilinear map
        extended), e.g. either side of a face, where the weights agree but the
        Jacobians differ; by default the cell that contains g.
        """
        g = np.asarray(g, dtype=float)
        cell = self._cell(g) if cell is None else np.asarray(cell, dtype=np.int64)
        weights, gradient = multilinear_weights(g - cell)
        nodes, exemplars = self._corner_nodes(cell)
        return Interpolation(exemplars, weights, gradient, weights @ nodes)

    def to_grid(self, p, *, clip=False):
        """Grid coordinates of setting p by inverting the cell maps.

        Raises
        ------
        OutOfRangeError
            If p lies beyond the allowed extrapolation and ``clip`` is False.
        """
        p = _check_point(p, self.n_dims)
        lower, upper = self.grid_bounds
        guess = self._approximate_grid(p)  # exact on a separable grid: no cell inversion
        slack = 1e-9  # rounding of a setting computed from grid coordinates on the bounds
        if np.all((guess >= lower - slack) & (guess <= upper + slack)):
            guess = np.minimum(np.maximum(guess, lower), upper)
            if self._separable:
                return guess
            if np.max(np.abs(self.to_setting(guess) - p)) <= 1e-12 * (1 + np.abs(p).max()):
                return guess
        best = None
        cells = itertools.product(*(range(n - 1) for n in self.shape))
        cells = sorted(
            (np.array(c) for c in cells),
            key=lambda c: np.sum((self._corner_nodes(c)[0].mean(axis=0) - p) ** 2),
        )
        for cell in cells:
            u = self._invert_cell(cell, p)
            if u is None:
                continue
            g = cell + u
            # Outside [0, 1] is only allowed on the grid's outer faces.
            inner_lo = np.where(cell == 0, lower, cell)
            inner_hi = np.where(cell == np.array(self.shape) - 2, upper, cell + 1)
            violation = np.sum(np.maximum(inner_lo - g, 0) + np.maximum(g - inner_hi, 0))
            own = np.sum(np.maximum(-u, 0) + np.maximum(u - 1, 0))
            if own <= 1e-12:
                return g
            if best is None or violation < best[0]:
                best = (violation, g)
        if best is not None and best[0] <= 1e-12:
            return best[1]
        if clip:
            return self._clip_onto_domain(p)
        raise OutOfRangeError(self._range_message(p))

    def _invert_cell(self, cell, p, max_iter=50):
        nodes, _ = self._corner_nodes(cell)
        u = np.full(self.n_dims, 0.5)
        for _ in range(max_iter):
            weights, gradient = multilinear_weights(u)
            residual = weights @ nodes - p
            jacobian = nodes.T @ gradient  # (d, d): d x / d u
            try:
                step = np.linalg.solve(jacobian, residual)
            except np.linalg.LinAlgError:
                return None
            u = u - step
            if np.max(np.abs(step)) < 1e-13 or np.max(np.abs(u)) > 1e3:
                break
        return (
            u
            if np.max(np.abs(u)) < 1e3
            and np.allclose(
                multilinear_weights(u)[0] @ nodes, p, rtol=0, atol=1e-9 * (1 + np.abs(p).max())
            )
            else None
        )

    def _clip_onto_domain(self, p):
        """Grid coordinates of the allowed setting nearest to p (projected gradient steps)."""
        from scipy.optimize import minimize

        lower, upper = self.grid_bounds
        start = np.clip(self._approximate_grid(p), lower, upper)
        result = minimize(
            lambda g: np.sum((self.to_setting(g) - p) ** 2),
            start,
            bounds=list(zip(lower, upper, strict=True)),
            method="L-BFGS-B",
        )
        return result.x

    @functools.cached_property
    def _axis_levels(self):
        """Mean setting of every level along every axis (list of arrays)."""
        return [
            np.array([np.take(self.nodes[..., k], j, axis=k).mean() for j in range(n)])
            for k, n in enumerate(self.shape)
        ]

    @functools.cached_property
    def _separable(self):
        """Whether every node lies on its levels' mean coordinates (no scatter within a
        level), so that the multilinear map is one piecewise linear map per axis and
        :meth:`_approximate_grid` inverts it exactly."""
        for k, levels in enumerate(self._axis_levels):
            along = [1] * self.n_dims
            along[k] = -1
            scatter = np.abs(self.nodes[..., k] - levels.reshape(along)).max()
            if scatter > 1e-13 * (1 + np.abs(levels).max()):
                return False
        return True

    def _approximate_grid(self, p):
        """Per-axis piecewise linear inverse of the level coordinates (exact on separable
        grids), extended linearly by the end cells beyond the outer levels."""
        g = np.empty(self.n_dims)
        for k, n in enumerate(self.shape):
            levels = self._axis_levels[k]
            cell = min(max(int(np.searchsorted(levels, p[k])) - 1, 0), n - 2)
            g[k] = cell + (p[k] - levels[cell]) / (levels[cell + 1] - levels[cell])
        return g

    def _range_message(self, p):
        lower, upper = self.grid_bounds
        corners = np.array(
            [self.to_setting(np.where(offset == 1, upper, lower)) for offset in self._offsets]
        )
        return (
            f"setting {np.round(p, 6).tolist()} lies outside the model's range: the "
            f"{'x'.join(map(str, self.shape))} exemplar grid extended by "
            f"{self.extrapolation:g} of a cell reaches from about "
            f"{np.round(corners.min(axis=0), 4).tolist()} to "
            f"{np.round(corners.max(axis=0), 4).tolist()}; pass clip=True to use the nearest "
            "allowed setting."
        )

    def interpolate(self, p, *, clip=False):
        """Exemplar weights at setting p, with d weight / d p."""
        g = self.to_grid(p, clip=clip)
        result = self.at_grid(g)
        jacobian_setting = self.settings_jacobian(g)  # d p / d g
        gradient = np.linalg.solve(jacobian_setting.T, result.jacobian.T).T
        return result._replace(jacobian=gradient)

    def settings_jacobian(self, g):
        """d p / d g at grid coordinates g, array of shape (d, d)."""
        cell = self._cell(g)
        _, gradient = multilinear_weights(np.asarray(g) - cell)
        nodes, _ = self._corner_nodes(cell)
        return nodes.T @ gradient


# --------------------------------------------------------------------------
# Scattered settings
# --------------------------------------------------------------------------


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
        p = _check_point(p, self.n_dims)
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
        p = _check_point(p, self.n_dims)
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
