"""Chunks in worker processes: joblib's loky executor, kept warm between calls.

loky starts its workers as fresh interpreters that never re-run the
caller's ``__main__``, so it works from a script without an
``if __name__ == "__main__":`` guard, from standard input, in IPython and
Jupyter; the executor and its workers are reused by later calls (and
stopped after :data:`IDLE_TIMEOUT` seconds without work). The shared object
travels as a :class:`~parametric_hmm.execution.shared.SharedRef`, so it
reaches each worker once per worker lifetime.

The calling process is one of the ``n_jobs`` workers: ``n_jobs = N`` runs
N - 1 worker processes, and the caller takes chunks from the same queue
whenever it would otherwise wait. So N cores run N computations, and a call
that has to start workers pays for N - 1 starts, not N.

How a call runs is decided from its measured cost. The calling process
computes the first two items itself (the probe); the smaller CPU time of the
two gives the per-item cost ``c`` of the call (the first item of a process
also pays for loading the compiled kernels); then

* the rest is computed in the calling process too when it is less work
  than :data:`MIN_PARALLEL_SECONDS` (warm workers), or, without warm
  workers, when it is less than S = :data:`START_CPU_SECONDS`: a worker that
  starts on a free core while the caller works joins after that long, so
  with N - 1 of them ``W`` seconds of work take ``(W + (N - 1) S) / N``,
  less than ``W`` only if ``W > S``. The workers are then started after the
  call, in the background, for the calls that follow;
* otherwise the chunks of :class:`Chunks` (shrinking as the work does, none
  under :data:`MIN_CHUNK_SECONDS` of work) are handed out, at most
  :data:`IN_FLIGHT` per worker process at a time, so that each always has
  its next chunk; the caller computes the others.

With an explicit ``chunk_size`` the items are not probed, the workers are
always started, and the caller takes chunks only once a worker's first
result has arrived (so the workers are certain to be used).

A worker process that dies (killed, out of memory) breaks loky's executor;
the chunks it held, and the others not yet returned, are handed to a fresh
executor, up to :data:`RESTARTS` times per call. Every chunk's result is
kept once, by its position, so nothing is lost or doubled.
"""

from __future__ import annotations

import atexit
import math
import pickle
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from .shared import publish, resolve
from .tasks import checked_chunk

__all__ = [
    "IDLE_TIMEOUT",
    "IN_FLIGHT",
    "MIN_CHUNK_SECONDS",
    "MIN_PARALLEL_SECONDS",
    "RESTARTS",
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
"""Seconds a worker process takes before its first result (an interpreter, the
library, loading its compiled kernels): less work than this, without running
workers, is finished in the calling process."""

MIN_CHUNK_SECONDS = 0.01
"""Least work per chunk: its hand-off (pickling the chunk and its results, two
messages) costs under 1 ms, which keeps the fixed cost under 10 % of the work."""

IN_FLIGHT = 2
"""Chunks handed to each worker process at once: one it works on, one waiting."""

GUIDED = 2
"""A worker process's chunk is the remaining items over this many per worker."""

RESTARTS = 2
"""Fresh executors a call may start after worker processes died, before it gives up."""

_ONE_THREAD = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
"""Each worker process is one core's worth: its BLAS runs one thread (as in joblib)."""

_LAST_CALL: dict[str, Any] = {}
_STOP_AT_EXIT: list[bool] = []


def map_in_processes(function, shared: Any, items: list, n_workers: int, chunk_size, bar):
    """``function(shared, chunk)`` over ``items`` on ``n_workers`` (> 1) workers, results in order.

    The workers are this process and ``n_workers - 1`` worker processes.
    ``chunk_size`` fixes the items per chunk (then the items are not probed
    and the worker processes are always used); ``bar`` counts completed items.
    """
    n_processes = n_workers - 1
    if chunk_size is not None:
        return _run(function, shared, items, n_processes, Chunks(len(items), chunk_size), bar)
    first, costs = [], []
    for item in items[:PROBE]:
        start = time.thread_time()
        first += checked_chunk(function(shared, [item]), 1)
        costs.append(time.thread_time() - start)
        bar.update(1)
    cost, rest = min(costs), items[PROBE:]
    warm = _is_warm(n_processes)
    if not rest or cost * len(rest) < (MIN_PARALLEL_SECONDS if warm else START_CPU_SECONDS):
        results = first + _serially(function, shared, rest, bar)
        if not warm:
            _start(shared, n_processes)
        return results
    least = math.ceil(MIN_CHUNK_SECONDS / max(cost, 1e-9))
    chunks = Chunks(len(rest), least, n_workers=n_workers, caller_helps=True)
    return first + _run(function, shared, rest, n_processes, chunks, bar)


class Chunks:
    """Which items go next, and to whom: the slices of a call, handed out as asked for.

    With ``n_workers``, chunks shrink as the work does (guided scheduling:
    a worker process's chunk is the remaining items over
    :data:`GUIDED` per worker, never under ``least``), so that the last
    chunks, which decide when the call ends, are small; a worker process gets
    chunks of ``least`` items until one of them has returned a result (one that
    is still starting could otherwise hold a large share of the work). The
    caller's own chunks are always ``least`` items, so that it comes back
    often to hand out work. Without ``n_workers`` every chunk has ``least``
    items, and with ``caller_helps=False`` the caller takes chunks only once a
    worker process's first result has arrived. Slices given back (lost with a
    dead worker) are handed out again first, to worker processes only: what
    killed a worker must not take the calling process with it.
    """

    def __init__(self, n_items: int, least: int, *, n_workers: int = 0, caller_helps=False):
        self.n_items, self.least, self.n_workers = n_items, max(1, least), n_workers
        self.caller_helps = caller_helps
        self.cut = 0
        self.workers_alive = False
        self.returned: deque[slice] = deque()

    def left(self, *, for_caller: bool = False) -> bool:
        """Whether any slice is still to be handed out (to the calling process)."""
        return self.cut < self.n_items or (bool(self.returned) and not for_caller)

    def next(self, *, for_caller: bool = False) -> slice:
        """The next slice, for a worker process or for the calling process."""
        if self.returned and not for_caller:
            return self.returned.popleft()
        size = self.least
        if self.n_workers and self.workers_alive and not for_caller:
            size = max(size, math.ceil((self.n_items - self.cut) / (GUIDED * self.n_workers)))
        chunk = slice(self.cut, min(self.n_items, self.cut + size))
        self.cut = chunk.stop
        return chunk

    def give_back(self, chunks) -> None:
        """Slices lost with a worker: handed out again before any other."""
        self.returned.extendleft(sorted(chunks, key=lambda s: s.start, reverse=True))


def _serially(function, shared, items, bar) -> list:
    results = checked_chunk(function(shared, items), len(items)) if items else []
    bar.update(len(results))
    return results


def _run(function, shared, items, n_processes, chunks: Chunks, bar) -> list:
    """The items on the worker processes and in this process; results in item order.

    The caller takes a chunk itself whenever no worker result is ready (see
    :class:`Chunks` for when it may). Chunks lost with a dead worker are handed
    out again, to a fresh executor.
    """
    executor, ref, restarts = _executor(n_processes), publish(shared), 0
    results: dict[int, list] = {}
    pending: dict = {}
    done = 0
    try:
        while done < len(items):
            while chunks.left() and len(pending) < IN_FLIGHT * n_processes:
                chunk = chunks.next()
                pending[executor.submit(_run_chunk, function, ref, items[chunk])] = chunk
            ready = [future for future in pending if future.done()]
            may_help = chunks.caller_helps or chunks.workers_alive
            if not ready and may_help and chunks.left(for_caller=True):
                chunk = chunks.next(for_caller=True)
                results[chunk.start] = _serially(function, shared, items[chunk], bar)
                done += len(results[chunk.start])
                continue
            if not ready:
                ready, _ = wait(pending, return_when=FIRST_COMPLETED)
            lost = None
            for future in ready:
                chunk = pending.pop(future)
                try:
                    chunk_results = future.result()
                except BrokenProcessPool as error:
                    lost = error
                    chunks.give_back([chunk])
                    continue
                results[chunk.start] = checked_chunk(chunk_results, chunk.stop - chunk.start)
                bar.update(len(results[chunk.start]))
                done += len(results[chunk.start])
                chunks.workers_alive = True
            if lost is not None:
                # A worker died and took the executor with it: everything still in
                # flight is handed out again, to a fresh executor.
                restarts += 1
                if restarts > RESTARTS:
                    raise RuntimeError(
                        f"worker processes died {restarts} times in one call (out of memory, "
                        f"or killed); run with n_jobs=1 to see the error in this process. The "
                        f"last death: {lost}"
                    ) from lost
                chunks.give_back(pending.values())
                pending.clear()
                executor = _executor(n_processes)
    finally:
        for future in pending:
            future.cancel()
    _LAST_CALL.update(n_processes=n_processes, time=time.monotonic(), executor=executor)
    return [r for start in sorted(results) for r in results[start]]


def _start(shared, n_processes: int) -> None:
    """Start the worker processes in the background, for the calls that follow.

    Called once a call's own work is done, so that it does not slow that call;
    each worker reads the shared object, so the next call finds them warm. At
    exit they are stopped without waiting for them.
    """
    try:
        ref = publish(shared)
    except (pickle.PicklingError, TypeError, AttributeError):
        return  # a shared object that cannot travel: this call's work is done anyway
    executor = _executor(n_processes)
    for _ in range(n_processes):
        executor.submit(_read_shared, ref)
    _LAST_CALL.update(n_processes=n_processes, time=time.monotonic(), executor=executor)
    if not _STOP_AT_EXIT:
        # Before loky's own exit hook, which would wait for the workers to finish
        # starting: this process's calls are all over by then, so stop them now.
        _STOP_AT_EXIT.append(True)
        getattr(threading, "_register_atexit", atexit.register)(shutdown)


def _read_shared(ref) -> None:
    """In a worker: read the shared object (and send nothing back)."""
    resolve(ref)


def _run_chunk(function, ref, chunk):
    """One task in a worker: the chunk, with the shared object its reference names."""
    return function(resolve(ref), chunk)


def _executor(n_processes: int):
    from joblib.externals.loky import get_reusable_executor

    return get_reusable_executor(max_workers=n_processes, timeout=IDLE_TIMEOUT, env=_ONE_THREAD)


def _is_warm(n_processes: int) -> bool:
    """Whether worker processes of this number ran the last call, recently enough to be alive."""
    return (
        _LAST_CALL.get("n_processes") == n_processes
        and time.monotonic() - _LAST_CALL["time"] < IDLE_TIMEOUT
    )


def shutdown() -> None:
    """Stop the worker processes (they also stop when idle and at exit)."""
    executor = _LAST_CALL.get("executor")
    _LAST_CALL.clear()
    if executor is not None:
        executor.shutdown(wait=False, kill_workers=True)
