"""Chunks in worker processes: joblib's loky executor, kept warm between calls.

loky starts its workers as fresh interpreters that never re-run the
caller's ``__main__``, so it works from a script without an
``if __name__ == "__main__":`` guard, from standard input, in IPython and
Jupyter; the executor and its workers are reused by later calls (and
stopped after :data:`IDLE_TIMEOUT` seconds without work). The shared object
travels as a :class:`~parametric_hmm.execution.shared.SharedRef`, so it
reaches each worker once per worker lifetime.

How a call runs is decided from its measured cost. The calling process
computes the first two items itself (the probe); the smaller CPU time of the
two gives the per-item cost ``c`` of the call (the first item of a process
also pays for loading the compiled kernels); then

* the rest is computed in the calling process too when it is less work
  than :data:`MIN_PARALLEL_SECONDS` (warm workers), or, without warm
  workers, when starting N of them would cost more than they give: they
  spend :data:`START_CPU_SECONDS` each, so N workers finish ``W`` seconds of
  work sooner only if ``W > N * START_CPU_SECONDS / (N - 1)`` (3 s for 2);
* otherwise chunks of at least :data:`MIN_CHUNK_SECONDS` of work go to the
  workers, at most :data:`IN_FLIGHT` per worker at a time, so that each
  always has its next chunk. While freshly started workers import the
  library, the calling process keeps taking chunks itself, until the first
  worker result arrives.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import FIRST_COMPLETED, wait
from typing import Any

from .shared import publish, resolve
from .tasks import CHUNKS_PER_WORKER, checked_chunk

__all__ = [
    "IDLE_TIMEOUT",
    "IN_FLIGHT",
    "MIN_CHUNK_SECONDS",
    "MIN_PARALLEL_SECONDS",
    "START_CPU_SECONDS",
    "map_in_processes",
    "shutdown",
]

PROBE = 2
"""Items the calling process computes first, to measure the cost of one."""

IDLE_TIMEOUT = 300.0
"""Seconds an idle worker process waits for work before it exits."""

MIN_PARALLEL_SECONDS = 0.02
"""Least work (seconds of one process) for which warm workers are used: a call
hands out chunks at about 0.3 ms each and gathers results at about as much."""

START_CPU_SECONDS = 1.5
"""CPU seconds a worker process spends before its first result: an interpreter,
the library (1.0-1.4 s measured on a 2-core machine) and loading its compiled
kernels (0.2-0.7 s)."""

MIN_CHUNK_SECONDS = 0.01
"""Least work per chunk: its hand-off (pickling the chunk and its results, two
messages) costs under 1 ms, which keeps the fixed cost under 10 % of the work."""

IN_FLIGHT = 2
"""Chunks handed to each worker at once: one it works on, one waiting."""

_ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
"""Each worker process is one core's worth: its BLAS runs one thread (as in joblib)."""

_LAST_CALL: dict[str, Any] = {}


def map_in_processes(function, shared: Any, items: list, n_workers: int, chunk_size, bar):
    """``function(shared, chunk)`` over ``items`` on ``n_workers`` processes; results in order.

    ``chunk_size`` fixes the items per chunk (then the items are not probed
    and the workers are always used); ``bar`` counts completed items.
    """
    if chunk_size is None:
        first, costs = [], []
        for item in items[:PROBE]:
            start = time.thread_time()
            first += checked_chunk(function(shared, [item]), 1)
            costs.append(time.thread_time() - start)
            bar.update(1)
        cost, rest = min(costs), items[PROBE:]
        warm = _is_warm(n_workers)
        least = MIN_PARALLEL_SECONDS if warm else _least_work_to_start(n_workers)
        if not rest or cost * len(rest) < least:
            return first + _serially(function, shared, rest, bar)
        chunk_size = _chunk_size(len(rest), n_workers, cost)
    else:
        first, rest, warm = [], items, _is_warm(n_workers)
    chunks = [rest[a : a + chunk_size] for a in range(0, len(rest), chunk_size)]
    return first + _run(function, shared, chunks, n_workers, help_start=not warm, bar=bar)


def _least_work_to_start(n_workers: int) -> float:
    """Seconds of work for which starting ``n_workers`` (> 1) processes pays."""
    return START_CPU_SECONDS * n_workers / (n_workers - 1)


def _chunk_size(n_items: int, n_workers: int, cost: float) -> int:
    """Items per chunk: :data:`CHUNKS_PER_WORKER` chunks per worker, none under
    :data:`MIN_CHUNK_SECONDS` of work."""
    balanced = math.ceil(n_items / (CHUNKS_PER_WORKER * n_workers))
    return max(1, balanced, math.ceil(MIN_CHUNK_SECONDS / max(cost, 1e-9)))


def _serially(function, shared, items, bar) -> list:
    results = checked_chunk(function(shared, items), len(items)) if items else []
    bar.update(len(results))
    return results


def _run(function, shared, chunks, n_workers, *, help_start, bar) -> list:
    """The chunks on the workers (and in this process while they start)."""
    executor = _executor(n_workers)
    ref = publish(shared)
    results: list = [None] * len(chunks)
    pending: dict = {}
    queued = iter(range(len(chunks)))
    remaining = len(chunks)
    try:
        while remaining:
            for k in queued:
                pending[executor.submit(_run_chunk, function, ref, chunks[k])] = k
                if len(pending) >= IN_FLIGHT * n_workers:
                    break
            if help_start and not any(future.done() for future in pending):
                k = next(queued, None)
                if k is not None:
                    results[k] = _serially(function, shared, chunks[k], bar)
                    remaining -= 1
                    continue
            help_start = False
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                k = pending.pop(future)
                results[k] = checked_chunk(future.result(), len(chunks[k]))
                bar.update(len(results[k]))
                remaining -= 1
    finally:
        for future in pending:
            future.cancel()
    _LAST_CALL.update(n_workers=n_workers, time=time.monotonic(), executor=executor)
    return [r for chunk in results for r in chunk]


def _run_chunk(function, ref, chunk):
    """One task in a worker: the chunk, with the shared object its reference names."""
    return function(resolve(ref), chunk)


def _executor(n_workers: int):
    from joblib.externals.loky import get_reusable_executor

    return get_reusable_executor(max_workers=n_workers, timeout=IDLE_TIMEOUT, env=_ONE_THREAD)


def _is_warm(n_workers: int) -> bool:
    """Whether workers of this number ran the last call, recently enough to be still alive."""
    return (
        _LAST_CALL.get("n_workers") == n_workers
        and time.monotonic() - _LAST_CALL["time"] < IDLE_TIMEOUT
    )


def shutdown() -> None:
    """Stop the worker processes (they also stop when idle and at exit)."""
    executor = _LAST_CALL.get("executor")
    _LAST_CALL.clear()
    if executor is not None:
        executor.shutdown(wait=True, kill_workers=True)
