"""Compiled-kernel backend selection.

The hot loops are written once as plain Python on NumPy arrays (the
*reference* form, readable and testable) and compiled with numba when it is
importable. Each kernel also has a vectorised pure-NumPy twin that is used
when numba is missing or when the environment variable
``PARAMETRIC_HMM_BACKEND=numpy`` is set; parity tests compare the two.
Compiled functions are cached on disk, so only the first process after an
install pays the compile time.
"""

from __future__ import annotations

import os

__all__ = ["BACKEND", "HAVE_NUMBA", "compile_kernel"]

try:
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is absent
    numba = None

HAVE_NUMBA = numba is not None
"""Whether numba is importable (the loop kernels are compiled)."""

_requested = os.environ.get("PARAMETRIC_HMM_BACKEND", "numba").strip().lower()
if _requested not in ("numba", "numpy"):
    raise ValueError(
        f"PARAMETRIC_HMM_BACKEND must be 'numba' or 'numpy', got {_requested!r}; "
        "unset it to use the default."
    )

BACKEND = "numba" if HAVE_NUMBA and _requested == "numba" else "numpy"
"""Backend used by the public entry points: ``"numba"`` or ``"numpy"``."""


def compile_kernel(function=None, *, fastmath=False):
    """Compile a loop kernel with numba, or return it unchanged without numba.

    ``fastmath`` takes numba's flag set; kernels whose inputs may hold
    ``-inf`` must not use the ``nnan``/``ninf`` flags.
    """

    def decorate(func):
        if numba is None:
            return func
        return numba.njit(cache=True, nogil=True, fastmath=fastmath)(func)

    return decorate(function) if function is not None else decorate
