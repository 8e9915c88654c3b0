"""Run independent pieces of work on every core: serially, in threads, in processes or on Dask.

One entry point, :func:`map_chunks`, serves ``score_many``,
``recognize_many``, the E-step and the exemplar models of ``fit`` and the
benchmark folds. The work is a function ``function(shared, chunk) -> list``
applied to contiguous chunks of the items; ``shared`` is what every chunk
needs (the models) and travels once per worker, not once per item. The
results come back as one list in the order of the items, and since every
item is computed by the same code on the same inputs whatever the chunking,
they are identical to the serial run (the tests compare them exactly).

Which kind of worker suits a caller is the caller's choice (``prefer``),
made by measurement:

* ``"threads"`` where the time is spent in the compiled kernels, which
  release the GIL (``nogil=True`` in ``jit.compile_kernel``): scoring
  (emission densities and the forward pass are all kernel) and EM training.
* ``"processes"`` where Python holds the GIL for most of the time: the
  setting search of ``recognize``, three quarters of whose time (in a
  profile of the paper setting) is NumPy and Python glue between kernel
  calls, so two threads could run it at most 1.15 times faster than one.

Processes come from a pool kept for the rest of the session (starting one
costs an import of the library, 1-2 s on a loaded 2-core machine), forked
from a server process where the platform has one (``forkserver``: safe in a
threaded parent, unlike ``fork``) and spawned elsewhere. The shared object is
pickled once per call into a temporary file that the tasks name (a pair of
models is 3.4 MB, 6.3 MB before the models left their caches of factors
out: sent with each of a call's chunks it cost more than a
recognition of 200 movements gained), and unpickled once per worker and
call; pickle is used only for this transport between our own processes,
and the file is removed when the call ends.
A Dask ``client`` sends the work to a cluster instead
(:mod:`parametric_hmm.execution.cluster`).
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import pickle
import tempfile
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from typing import Any

from .tasks import checked_chunk, progress_bar, run_chunk

__all__ = [
    "PREFER",
    "Each",
    "chunk_slices",
    "effective_n_jobs",
    "is_path",
    "map_chunks",
    "shutdown",
]

PREFER = ("threads", "processes")

CHUNKS_PER_WORKER = 8
"""Chunks per local worker: enough to balance uneven items, few enough that
per-chunk costs (task hand-off, 0.2-0.3 ms) stay negligible. With 2 ms
recognitions the last chunk's wait weighs: ``recognize_many`` of 200
movements on 2 workers took 1.62x the serial speed with 4 chunks per worker,
1.78x with 8 and 1.75x with 16 (one run, medians of 5)."""

_POOLS: dict[int, ProcessPoolExecutor] = {}
_WORKER_SHARED: tuple[str, Any] | None = None


def effective_n_jobs(n_jobs: int | None) -> int:
    """The number of workers ``n_jobs`` asks for on this machine.

    ``None`` and ``1`` mean serial; ``-1`` every core this process may use,
    ``-2`` all but one, and so on (the joblib convention).
    """
    if n_jobs is None:
        return 1
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs == 0:
        raise ValueError(
            f"n_jobs must be a positive number of workers, or -1 for every core "
            f"(-2 for all but one, ...), got {n_jobs!r}."
        )
    if n_jobs > 0:
        return n_jobs
    return max(1, _available_cores() + 1 + n_jobs)


def _available_cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def chunk_slices(n_items: int, n_chunks: int) -> list[slice]:
    """Split ``range(n_items)`` into at most ``n_chunks`` contiguous slices of near-equal size."""
    n_chunks = max(1, min(n_chunks, n_items))
    bounds = [round(k * n_items / n_chunks) for k in range(n_chunks + 1)]
    return [slice(a, b) for a, b in itertools.pairwise(bounds) if b > a]


def map_chunks(
    function: Callable[[Any, list], list],
    items: Sequence,
    *,
    shared: Any = None,
    n_jobs: int | None = None,
    prefer: str = "threads",
    client: Any = None,
    chunk_size: int | None = None,
    progress: bool = False,
    description: str = "",
) -> list:
    """``function(shared, chunk)`` over contiguous chunks of ``items``, results in item order.

    Parameters
    ----------
    function : callable (shared, list of items) -> list
        Returns one result per item of its chunk. It must be a module-level
        function (picklable) for processes and Dask.
    items : sequence
    shared : object
        Passed to every call; sent once per worker.
    n_jobs : int, optional
        Local workers (see :func:`effective_n_jobs`); ``None`` or 1 runs
        serially in this thread, as one chunk.
    prefer : {"threads", "processes"}
        The kind of local worker.
    client : dask.distributed.Client, optional
        Run on this Dask cluster instead (``n_jobs`` and ``prefer`` are then
        not used); see :func:`parametric_hmm.execution.cluster.map_chunks_on_cluster`.
    chunk_size : int, optional
        Items per chunk; by default :data:`CHUNKS_PER_WORKER` chunks per
        worker (for Dask: sized for the cluster's threads).
    progress : bool
        A progress bar over completed items.
    description : str
        Its label.

    Returns
    -------
    list
        One result per item, in the order of ``items``.
    """
    if prefer not in PREFER:
        raise ValueError(f"prefer must be one of {PREFER}, got {prefer!r}.")
    items = list(items)
    if client is not None:
        from .cluster import map_chunks_on_cluster

        return map_chunks_on_cluster(
            client, function, items, shared=shared, chunk_size=chunk_size,
            progress=progress, description=description,
        )  # fmt: skip
    n_workers = min(effective_n_jobs(n_jobs), max(1, len(items)))
    if chunk_size is not None and (isinstance(chunk_size, bool) or chunk_size < 1):
        raise ValueError(f"chunk_size must be a positive number of items, got {chunk_size!r}.")
    if chunk_size is not None:
        n_chunks = -(-len(items) // chunk_size)
    elif n_workers == 1:
        # One batch call, or one call per item when a bar should move.
        n_chunks = len(items) if progress else 1
    else:
        n_chunks = CHUNKS_PER_WORKER * n_workers
    slices = chunk_slices(len(items), n_chunks)
    if n_workers == 1:
        with progress_bar(len(items), progress, description) as bar:
            return [r for s in slices for r in _advance(bar, function(shared, items[s]), s)]
    if prefer == "threads":
        with ThreadPoolExecutor(n_workers) as executor:
            return _gather(executor, run_chunk, function, shared, items, slices, progress,
                           description)  # fmt: skip
    handle, path = tempfile.mkstemp(prefix="phmm-shared-", suffix=".pickle")
    try:
        with os.fdopen(handle, "wb") as file:
            pickle.dump(shared, file, pickle.HIGHEST_PROTOCOL)
        call = _SharedInProcess(uuid.uuid4().hex, path)
        return _gather(_process_pool(n_workers), _run_chunk_in_process, function, call, items,
                       slices, progress, description)  # fmt: skip
    except BaseException:
        # A pool whose worker died (BrokenProcessPool) or that was interrupted
        # is not reused.
        _drop_pool(n_workers)
        raise
    finally:
        os.unlink(path)


class Each:
    """A chunk function: ``[function(shared, item) for item in chunk]``.

    ``function`` must be picklable for processes and Dask (a module-level
    function or a method looked up on its class, e.g.
    ``Each(MovementRecognizer.recognize)``). With ``load``, items given as
    paths (``str`` or ``os.PathLike``) are read first by ``load(path, rate)``
    (e.g. :func:`parametric_hmm.datasets.load_sequence`) where the chunk
    runs: a worker process, or a cluster node reading shared storage.
    """

    def __init__(
        self, function: Callable, *, load: Callable | None = None, rate: float | None = None
    ):
        self.function = function
        self.load = load
        self.rate = rate

    def __call__(self, shared, chunk: list) -> list:
        if self.load is not None:
            chunk = [self.load(x, self.rate) if is_path(x) else x for x in chunk]
        return [self.function(shared, item) for item in chunk]


def is_path(item) -> bool:
    """Whether an item names a file (``str`` or ``os.PathLike``) rather than holding frames."""
    return isinstance(item, (str, os.PathLike))


def shutdown() -> None:
    """Stop the worker processes kept for ``prefer="processes"`` (they also stop at exit)."""
    for n_workers in list(_POOLS):
        _drop_pool(n_workers)


# --------------------------------------------------------------------------
# Local execution
# --------------------------------------------------------------------------


def _gather(executor: Executor, runner, function, shared, items, slices, progress, description):
    """Submit one task per slice and collect the results in item order as they complete."""
    results: list = [None] * len(slices)
    with progress_bar(len(items), progress, description) as bar:
        pending = {
            executor.submit(runner, function, shared, items[s]): k for k, s in enumerate(slices)
        }
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    k = pending.pop(future)
                    results[k] = _advance(bar, future.result(), slices[k])
        finally:
            for future in pending:
                future.cancel()
    return [r for chunk in results for r in chunk]


def _advance(bar, results, s: slice) -> list:
    results = checked_chunk(results, s.stop - s.start)
    bar.update(len(results))
    return results


class _SharedInProcess:
    """Where a call's shared object lies, pickled once by the parent: unpickled once per
    worker and call (``token`` names the call)."""

    def __init__(self, token: str, path: str):
        self.token = token
        self.path = path


def _run_chunk_in_process(function, call: _SharedInProcess, chunk):
    global _WORKER_SHARED
    if _WORKER_SHARED is None or _WORKER_SHARED[0] != call.token:
        with open(call.path, "rb") as file:
            _WORKER_SHARED = (call.token, pickle.load(file))
    return function(_WORKER_SHARED[1], chunk)


def _process_pool(n_workers: int) -> ProcessPoolExecutor:
    pool = _POOLS.get(n_workers)
    if pool is None:
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if context.get_start_method() == "forkserver":
            context.set_forkserver_preload(["parametric_hmm"])
        pool = _POOLS[n_workers] = ProcessPoolExecutor(n_workers, mp_context=context)
    return pool


def _drop_pool(n_workers: int) -> None:
    pool = _POOLS.pop(n_workers, None)
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)
