"""Rectilinear rasters of 2-D settings: cells, the inner region, means per cell, corners."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Raster(NamedTuple):
    """A rectilinear raster of 2-D settings."""

    xs: np.ndarray
    """(n_cols,) distinct x, increasing, metres."""
    ys: np.ndarray
    """(n_rows,) distinct y, increasing, metres."""
    cells: np.ndarray
    """(K, 2) int: (row, column) of every setting."""

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.ys), len(self.xs)


def _levels(values: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Distinct values (within tol) and the level index of every value."""
    order = np.sort(values)
    starts = np.concatenate([[True], np.diff(order) > tol])
    groups = np.cumsum(starts) - 1
    levels = np.array([order[groups == g].mean() for g in range(groups[-1] + 1)])
    index = np.argmin(np.abs(values[:, None] - levels[None, :]), axis=1)
    return levels, index


def raster_of(settings, tol: float = 1e-3) -> Raster:
    """The raster that 2-D settings lie on.

    Parameters
    ----------
    settings : array-like of shape (K, 2)
        Table-top (x, y), metres; repeated settings allowed.
    tol : float
        Coordinates closer than this (metres) are the same raster line.

    Returns
    -------
    Raster
    """
    settings = np.asarray(settings, dtype=float)
    if settings.ndim != 2 or settings.shape[1] != 2 or len(settings) == 0:
        raise ValueError(f"settings must have shape (K, 2), got {settings.shape}")
    xs, columns = _levels(settings[:, 0], tol)
    ys, rows = _levels(settings[:, 1], tol)
    return Raster(xs, ys, np.column_stack([rows, columns]))


def inner_mask(shape: tuple[int, int]) -> np.ndarray:
    """Boolean (n_rows, n_cols): True for the cells not on the raster's outer border.

    For the paper's 5x7 test raster these are the 3x5 positions strictly
    inside, where the arm is not fully stretched and no extrapolation is needed.
    """
    n_rows, n_cols = shape
    if n_rows < 3 or n_cols < 3:
        raise ValueError(f"a raster needs at least 3x3 cells to have an inner region, got {shape}")
    mask = np.zeros(shape, dtype=bool)
    mask[1:-1, 1:-1] = True
    return mask


def raster_mean(raster: Raster, values, mask=None) -> np.ndarray:
    """Mean of ``values`` per raster cell, (n_rows, n_cols); NaN where a cell has none.

    Parameters
    ----------
    raster : Raster
    values : array-like of shape (K,)
        One value per setting of the raster (NaN values are ignored).
    mask : bool array of shape (K,), optional
        Use only these values.
    """
    values = np.asarray(values, dtype=float)
    if values.shape != (len(raster.cells),):
        raise ValueError(f"values must have shape ({len(raster.cells)},), got {values.shape}")
    keep = np.isfinite(values)
    if mask is not None:
        keep &= np.asarray(mask, dtype=bool)
    sums = np.zeros(raster.shape)
    counts = np.zeros(raster.shape)
    rows, cols = raster.cells[keep].T
    np.add.at(sums, (rows, cols), values[keep])
    np.add.at(counts, (rows, cols), 1.0)
    with np.errstate(invalid="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1.0), np.nan)


def corner_subset(movements):
    """The sequences of the four outer-corner settings of each type's raster (the 2x2 design).

    Parameters
    ----------
    movements : MovementSet
        Training movements, 2-D settings on a raster of at least 2x2 per type.

    Returns
    -------
    MovementSet
    """
    keep = np.zeros(len(movements), dtype=bool)
    labels = np.array(movements.labels)
    for kind in dict.fromkeys(movements.labels):
        rows = np.flatnonzero(labels == kind)
        raster = raster_of(movements.settings[rows])
        if min(raster.shape) < 2:
            raise ValueError(f"type {kind!r} has a {raster.shape} raster; corners need 2x2")
        last = np.array(raster.shape) - 1
        on_corner = np.all((raster.cells == 0) | (raster.cells == last), axis=1)
        keep[rows[on_corner]] = True
    return movements[keep]
