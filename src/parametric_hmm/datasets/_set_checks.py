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
    "check_metadata",
    "check_parameters",
    "check_point_names",
    "check_rates",
    "check_sequences",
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


def check_parameters(parameters, n_sequences: int) -> np.ndarray:
    array = np.array(parameters, dtype=float)
    if array.ndim == 1:
        array = array.reshape(-1, 1)
    if array.ndim != 2 or array.shape[0] != n_sequences:
        raise ValueError(
            f"parameters must have shape (n_sequences, d) = ({n_sequences}, d) "
            f"(got {np.shape(parameters)})"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError("parameters must be finite")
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


def check_point_names(point_names, n_dims: int) -> tuple[str, ...]:
    if point_names is None:
        if n_dims % 3:
            raise ValueError(
                f"cannot name points for D={n_dims} columns (not a multiple of 3); pass point_names"
            )
        return tuple(f"p{k}" for k in range(n_dims // 3))
    names = check_strings(point_names, len(tuple(point_names)), "point_names")
    if not names:
        raise ValueError("point_names must name at least one point")
    if len(set(names)) != len(names):
        raise ValueError(f"point_names must be unique (got {list(names)})")
    if n_dims % len(names):
        raise ValueError(
            f"D={n_dims} columns do not split evenly over {len(names)} points {list(names)}"
        )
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
