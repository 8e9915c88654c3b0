"""Input checks shared by the metrics: equal frame widths and integer arguments."""

from __future__ import annotations

import numbers

import numpy as np

from .._validation import check_count


def check_same_dims(a: np.ndarray, b: np.ndarray, names: str) -> None:
    """Raise a ValueError unless the (n_frames, n_dims) arrays ``a`` and ``b`` share ``n_dims``."""
    if a.shape[1] != b.shape[1]:
        raise ValueError(
            f"{names} must have the same number of dimensions per frame "
            f"(got {a.shape[1]} and {b.shape[1]})"
        )


def check_integer(value, name: str, *, minimum: int) -> int:
    """``value`` as an int: a TypeError if it is no integer, a ValueError if below ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer (got {value!r})")
    return check_count(value, name, minimum=minimum)
