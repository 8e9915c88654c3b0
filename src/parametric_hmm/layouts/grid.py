"""The rectilinear grid layout: exemplars on a (possibly distorted) grid of settings.

A layout turns a query setting ``p`` (task-space units, e.g. metres on the
table) into the exemplars to blend and their weights, plus the derivative
of the weights with respect to ``p`` for gradient-based recognition.

:class:`RectilinearGrid`
    Exemplars on a (possibly distorted) grid, n_1 x ... x n_d nodes, d = 1..3.
    Weights are multilinear in the cell coordinates ``u`` in [0, 1]^d, and
    ``u`` is found by inverting the cell's multilinear map with Newton's
    method, so measured positions need not be exactly regular (docs/design.md §1.3).
    Grid coordinates ``g = cell index + u`` run from 0 to n_k - 1 per axis.

The other layouts (:mod:`parametric_hmm.layouts`) share its interface. All
allow slight extrapolation, ``extrapolation`` (eps) of a cell beyond the
outer cells (grid), barycentric weights down to ``-eps`` (scattered) or eps
of the settings' extent (linear); further out they raise
:class:`OutOfRangeError`, or clip onto the allowed domain when asked to.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from ..exceptions import OutOfRangeError
from .base import Interpolation, check_point

__all__ = ["RectilinearGrid", "multilinear_weights"]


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

    def cell_of(self, g):
        """(d,) int index of the cell holding grid coordinates g (the outer cells extend)."""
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
        cell = self.cell_of(g)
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
        cell = self.cell_of(g) if cell is None else np.asarray(cell, dtype=np.int64)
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
        p = check_point(p, self.n_dims)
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
        cell = self.cell_of(g)
        _, gradient = multilinear_weights(np.asarray(g) - cell)
        nodes, _ = self._corner_nodes(cell)
        return nodes.T @ gradient
