"""Checks and small utilities on plain arrays, shared by data, models and metrics.

The bottom of the package: it imports only NumPy, so data containers,
models and metrics can all use it without importing each other.

:func:`check_count`
    an integer argument with a minimum (a count of states, folds, samples).
:func:`check_frames`
    one array of frames (the one validator of every public entry point).
:func:`check_sequences`
    a list of such arrays of one dimension.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "check_count",
    "check_frames",
    "check_nonnegative",
    "check_sequences",
]


def check_count(value, name: str, *, minimum: int = 1) -> int:
    """``value`` as an int if it is an integer >= ``minimum`` (not a bool); else a ValueError.

    The message names the argument and the value got.
    """
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or value < minimum
    ):
        rule = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise ValueError(f"{name} must be {rule}, got {value!r}.")
    return int(value)


def check_nonnegative(value, name: str, *, alternative: str | None = None) -> float:
    """``value`` as a float if it is a finite real number >= 0 (not a bool); else a ValueError.

    ``alternative`` names what else the caller accepts, for the message (``"'loo'"``).
    """
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not np.isfinite(value)
        or value < 0
    ):
        also = "" if alternative is None else f" or {alternative}"
        raise ValueError(f"{name} must be a finite number >= 0{also}, got {value!r}.")
    return float(value)


def check_frames(
    X,
    name: str = "X",
    *,
    n_dims: int | None = None,
    rows: str = "n_frames",
    allow_1d: bool = False,
) -> np.ndarray:
    """Return ``X`` as a finite C-contiguous float64 array of shape (n_rows, n_dims) or raise.

    Parameters
    ----------
    X : array_like of shape (n_rows, n_dims), or (n_rows,) with ``allow_1d``
    name : str
        How the error messages call the array.
    n_dims : int, optional
        Required number of columns (the model's frame dimension).
    rows : str
        What a row is, for the messages (``"n_frames"``, ``"n_items"``).
    allow_1d : bool
        Accept a 1-D array as one column.

    Raises
    ------
    TypeError
        If ``X`` is not numeric.
    ValueError
        If it has the wrong shape, no rows or columns, the wrong dimension,
        or NaN or infinite values (the message lists the rows).
    """
    shape = f"({rows}, n_dims)"
    try:
        X = np.ascontiguousarray(X, dtype=float)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be a numeric array of shape {shape}.") from error
    if allow_1d and X.ndim == 1:
        X = np.ascontiguousarray(X[:, None])
    if X.ndim != 2:
        raise ValueError(
            f"{name} must have shape {shape}, got shape {X.shape}; "
            "reshape a single coordinate with X[:, None]."
        )
    if X.shape[0] == 0 or X.shape[1] == 0:
        raise ValueError(f"{name} is empty (shape {X.shape}): it needs at least one row.")
    if n_dims is not None and X.shape[1] != n_dims:
        raise ValueError(f"{name} has {X.shape[1]} dimensions, the model expects {n_dims}.")
    if not np.all(np.isfinite(X)):
        bad = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
        raise ValueError(
            f"{name} contains NaN or infinite values in rows {bad[:10].tolist()}"
            f"{' ...' if bad.size > 10 else ''}; fill gaps first "
            "(parametric_hmm.datasets.fill_gaps) or drop those rows."
        )
    return X


def check_sequences(sequences, n_dims: int | None = None, name: str = "sequence") -> list:
    """Validate a non-empty list of (n_frames, n_dims) arrays of one dimension.

    Returns
    -------
    list of float64 arrays of shape (n_frames_k, n_dims)
    """
    if isinstance(sequences, np.ndarray) and sequences.ndim == 2:
        raise TypeError("sequences must be a list of (n_frames, n_dims) arrays; wrap one as [X].")
    sequences = list(sequences)
    if not sequences:
        raise ValueError("sequences is empty: give at least one (n_frames, n_dims) array.")
    checked = []
    for k, X in enumerate(sequences):
        X = check_frames(X, f"{name} {k}", n_dims=n_dims)
        n_dims = X.shape[1]
        checked.append(X)
    return checked
