"""Small dense linear algebra on one BLAS thread.

The trajectory Gaussian factorises twenty 21 x 21 covariances and multiplies
matrices of a few hundred entries. OpenBLAS splits even such calls over its
threads, and waking them costs more than the work, most of all when the
other cores are busy (``benchmarks/bench_hmm.py --blas-threads N`` shows it).
:func:`serial_blas` runs a function with the BLAS pool limited to one thread
and restores it afterwards (a few microseconds); calls nested inside such a
function (``synthesize`` calling ``trajectory_gaussian`` and ``condition``)
skip that step.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from functools import cache, wraps
from typing import TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["serial_blas"]

F = TypeVar("F", bound=Callable)

_serial = threading.local()


@cache
def _controller() -> ThreadpoolController:
    """The process's BLAS libraries, found once (scanning them takes milliseconds)."""
    return ThreadpoolController()


def serial_blas(function: F) -> F:
    """Decorate ``function`` to run with one BLAS thread."""

    @wraps(function)
    def with_one_thread(*args, **kwargs):
        if getattr(_serial, "active", False):
            return function(*args, **kwargs)
        with _controller().limit(limits=1, user_api="blas"):
            _serial.active = True
            try:
                return function(*args, **kwargs)
            finally:
                _serial.active = False

    return with_one_thread  # type: ignore[return-value]
