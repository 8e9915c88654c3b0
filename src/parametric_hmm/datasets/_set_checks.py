"""Validation of what a :class:`~parametric_hmm.datasets.MovementSet` is built from.

Each check takes a constructor argument as given and returns it in the form
the set stores (tuples of str, read-only float arrays), or raises a
``ValueError`` / ``TypeError`` naming what was expected and what was got.
"""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np

__all__ = [
    "check_columns",
    "check_joinable",
    "check_metadata",
    "check_rates",
    "check_sequences",
    "check_settings",
    "check_strings",
]


def check_sequences(sequences) -> tuple[np.ndarray, ...]:
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        raise TypeError(
            "sequences must be a list of (T_k, D) arrays (got one 2-D array; wrap it in a list)"
        )
    try:
        items = list(sequences)
    except TypeError:
        raise TypeError(
            f"sequences must be a list of (T_k, D) arrays (got {type(sequences).__name__})"
        ) from None
    if not items:
        raise ValueError("a MovementSet needs at least one sequence (got none)")
    checked = []
    for k, item in enumerate(items):
        X = np.array(item, dtype=float)
        if X.ndim != 2 or X.shape[0] < 1 or X.shape[1] < 1:
            raise ValueError(
                f"sequence {k} must be a 2-D array of shape (n_frames, n_dims) with at least "
                f"one frame and one column (got shape {X.shape})"
            )
        if X.shape[1] != (checked[0].shape[1] if checked else X.shape[1]):
            raise ValueError(
                f"all sequences must have the same number of columns D: sequence 0 has "
                f"{checked[0].shape[1]}, sequence {k} has {X.shape[1]}"
            )
        if not np.all(np.isfinite(X)):
            frames = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
            raise ValueError(
                f"sequence {k} has non-finite values in frames {_frame_list(frames)}; "
                "fill marker gaps first (parametric_hmm.datasets.fill_gaps)"
            )
        X.setflags(write=False)
        checked.append(X)
    return tuple(checked)


def check_strings(values, n_sequences: int, name: str) -> tuple[str, ...]:
    if isinstance(values, str):
        raise TypeError(f"{name} must be a sequence of str, one per sequence (got one str)")
    values = tuple(values)
    if len(values) != n_sequences:
        raise ValueError(
            f"{name} must have one entry per sequence: {n_sequences} (got {len(values)})"
        )
    for value in values:
        if not isinstance(value, str):
            raise TypeError(f"{name} must be strings (got {type(value).__name__}: {value!r})")
    return values


def check_settings(parameters, n_sequences: int) -> np.ndarray:
    array = np.array(parameters, dtype=float)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    if array.ndim != 2 or array.shape[0] != n_sequences:
        raise ValueError(
            f"settings must have shape (n_sequences, d) = ({n_sequences}, d) "
            f"(got {np.shape(parameters)})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError("settings must be finite")
    array.setflags(write=False)
    return array


def check_rates(rate, n_sequences: int) -> np.ndarray:
    array = np.array(rate, dtype=float)
    if array.ndim == 0:
        array = np.full(n_sequences, float(array))
    if array.shape != (n_sequences,):
        raise ValueError(
            f"rate must be one number or one per sequence, shape ({n_sequences},) "
            f"(got shape {np.shape(rate)})"
        )
    if not np.all(np.isfinite(array) & (array > 0)):
        raise ValueError(f"rate must be positive and finite, in Hz (got {rate!r})")
    array.setflags(write=False)
    return array


def check_columns(
    point_names, point_dim, column_names, units, n_dims: int
) -> tuple[tuple[str, ...], int, tuple[str, ...], str]:
    """(point names, point_dim, extra column names, units) for sequences of D = ``n_dims``.

    The first ``len(point_names) * point_dim`` columns are the points, the
    rest are named by ``column_names``. Without ``point_names`` the points
    are ``"p0", "p1", ...``, as many as the point columns hold.
    """
    if isinstance(point_dim, bool) or point_dim not in (2, 3):
        raise ValueError(f"point_dim must be 2 or 3 coordinates per point (got {point_dim!r})")
    point_dim = int(point_dim)
    extra = () if column_names is None else _unique_names(column_names, "column_names")
    n_point_columns = n_dims - len(extra)
    if n_point_columns < 0:
        raise ValueError(f"{len(extra)} column_names for D={n_dims} columns; name at most {n_dims}")
    if point_names is None:
        if n_point_columns % point_dim:
            raise ValueError(
                f"cannot name points for {n_point_columns} point columns (D={n_dims} minus "
                f"{len(extra)} named columns), not a multiple of point_dim={point_dim}; "
                "pass point_names, column_names or point_dim"
            )
        names = tuple(f"p{k}" for k in range(n_point_columns // point_dim))
    else:
        names = _unique_names(point_names, "point_names")
        if len(names) * point_dim != n_point_columns:
            raise ValueError(
                f"D={n_dims} columns do not split evenly into the points {list(names)} x "
                f"point_dim={point_dim} and the named columns {list(extra)}"
            )
    if not names and not extra:
        raise ValueError("point_names must name at least one point (or pass column_names)")
    shared = sorted(set(names) & set(extra))
    if shared:
        raise ValueError(f"{shared} are both point_names and column_names; use distinct names")
    if not isinstance(units, str):
        raise TypeError(f'units must be a str such as "m", "px" or "rad" (got {units!r})')
    return names, point_dim, extra, units


def _unique_names(values, name: str) -> tuple[str, ...]:
    if isinstance(values, str):
        raise TypeError(f"{name} must be a sequence of str (got one str: {values!r})")
    names = tuple(values)
    for value in names:
        if not isinstance(value, str):
            raise TypeError(f"{name} must be strings (got {type(value).__name__}: {value!r})")
    if len(set(names)) != len(names):
        raise ValueError(f"{name} must be unique (got {list(names)})")
    return names


def check_metadata(metadata) -> dict:
    if metadata is None:
        return {}
    if not isinstance(metadata, Mapping):
        raise TypeError(f"metadata must be a mapping (got {type(metadata).__name__})")
    try:
        return json.loads(json.dumps(dict(metadata)))
    except TypeError as error:
        raise TypeError(f"metadata must be JSON serialisable: {error}") from None


def _frame_list(frames: np.ndarray, limit: int = 8) -> str:
    shown = ", ".join(str(int(f)) for f in frames[:limit])
    return shown + (f", ... ({len(frames)} frames)" if len(frames) > limit else "")


def _layout(movements) -> tuple:
    return movements.point_names, movements.point_dim, movements.column_names, movements.units


def _describe_layout(movements) -> str:
    return (
        f"points {movements.point_names} x {movements.point_dim} in {movements.units or '?'}, "
        f"columns {movements.column_names}"
    )


def check_joinable(sets: list, kind: type) -> list:
    """``sets`` if they can be concatenated: MovementSets of one column layout and d."""
    if not sets:
        raise ValueError("concat needs at least one MovementSet (got none)")
    for item in sets:
        if not isinstance(item, kind):
            raise TypeError(f"concat joins MovementSets (got {type(item).__name__})")
    first = sets[0]
    for item in sets[1:]:
        if _layout(item) != _layout(first):
            raise ValueError(
                "cannot concatenate sets with different columns: "
                f"{_describe_layout(first)} vs {_describe_layout(item)}"
            )
        if item.settings.shape[1] != first.settings.shape[1]:
            raise ValueError(
                "cannot concatenate sets with settings of different dimension: "
                f"d={first.settings.shape[1]} vs d={item.settings.shape[1]}"
            )
    return sets
