"""Small dense linear algebra on one BLAS thread.

The trajectory Gaussian factorises twenty 21 x 21 covariances and multiplies
matrices of a few hundred entries. OpenBLAS splits even such calls over its
threads, and waking them costs more than the work: measured on this
project's 2-core machine with one other process running, ``synthesize`` for
the paper model took 16 ms with two BLAS threads and 2.4 ms with one (80 ms
against 15 ms at a load of 10). :func:`serial_blas` runs a function with the
BLAS pool limited to one thread and restores it afterwards (about 10 µs).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache, wraps
from typing import TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["serial_blas"]

F = TypeVar("F", bound=Callable)


@cache
def _controller() -> ThreadpoolController:
    """The process's BLAS libraries, found once (scanning them takes milliseconds)."""
    return ThreadpoolController()


def serial_blas(function: F) -> F:
    """Decorate ``function`` to run with one BLAS thread."""

    @wraps(function)
    def with_one_thread(*args, **kwargs):
        with _controller().limit(limits=1, user_api="blas"):
            return function(*args, **kwargs)

    return with_one_thread  # type: ignore[return-value]
