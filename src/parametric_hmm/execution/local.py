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

Processes come from joblib's loky executor, kept warm between calls, and
the shared object reaches each of them once per worker lifetime
(:mod:`parametric_hmm.execution.processes`, :mod:`parametric_hmm.execution.shared`);
a call whose measured work is too small to pay for them runs in the calling
process. Inside a Dask worker the cluster already gives every core its
work, so local parallelism there runs serially (and says so once per process),
as does a call made inside a chunk that already runs in a thread of another.
A Dask ``client`` sends the work to a cluster instead
(:mod:`parametric_hmm.execution.cluster`).
"""

from __future__ import annotations

import itertools
import os
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from typing import Any

from . import processes
from .tasks import CHUNKS_PER_WORKER, checked_chunk, progress_bar, run_chunk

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

_SAID_SERIAL_IN_DASK: list[bool] = []
_THREAD_POOLS: dict[int, ThreadPoolExecutor] = {}
_IN_THREAD_POOL = threading.local()


def effective_n_jobs(n_jobs: int | None) -> int:
    """The number of workers ``n_jobs`` asks for on this machine.

    ``None`` takes the ``n_jobs`` of an enclosing ``joblib.parallel_config``
    (serial without one); ``1`` means serial; ``-1`` every core this process
    may use, ``-2`` all but one, and so on (the joblib convention).
    """
    if n_jobs is None:
        n_jobs = _configured_n_jobs()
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


def _configured_n_jobs() -> int | None:
    """The ``n_jobs`` of an enclosing ``joblib.parallel_config``, if any."""
    if "joblib" not in sys.modules:
        return None
    from joblib.parallel import get_active_backend

    return get_active_backend()[1]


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
        Passed to every call; reaches each worker process once per lifetime.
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
    if chunk_size is not None and (isinstance(chunk_size, bool) or chunk_size < 1):
        raise ValueError(f"chunk_size must be a positive number of items, got {chunk_size!r}.")
    n_workers = min(effective_n_jobs(n_jobs), max(1, len(items)))
    if n_workers > 1 and (getattr(_IN_THREAD_POOL, "active", False) or _in_dask_worker()):
        # In a chunk of an outer call's threads, or in a Dask task: those use every core.
        n_workers = 1
    with progress_bar(len(items), progress, description) as bar:
        if n_workers > 1 and prefer == "processes":
            return processes.map_in_processes(function, shared, items, n_workers, chunk_size, bar)
        if chunk_size is not None:
            n_chunks = -(-len(items) // chunk_size)
        elif n_workers == 1:
            # One batch call, or one call per item when a bar should move.
            n_chunks = len(items) if progress else 1
        else:
            n_chunks = CHUNKS_PER_WORKER * n_workers
        slices = chunk_slices(len(items), n_chunks)
        if n_workers == 1:
            return [r for s in slices for r in _advance(bar, function(shared, items[s]), s)]
        return _gather(_thread_pool(n_workers), function, shared, items, slices, bar)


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
    """Stop the worker threads and processes kept for later calls (processes also stop
    when idle, both at exit)."""
    for n_workers in list(_THREAD_POOLS):
        _THREAD_POOLS.pop(n_workers).shutdown(wait=True)
    processes.shutdown()


def _in_dask_worker() -> bool:
    """Whether this runs in a task of a Dask worker (then said once per process)."""
    if "distributed" not in sys.modules:
        return False
    from distributed import get_worker

    try:
        get_worker()
    except ValueError:
        return False
    if not _SAID_SERIAL_IN_DASK:
        _SAID_SERIAL_IN_DASK.append(True)
        warnings.warn(
            "n_jobs asks for local workers inside a Dask worker, where the cluster already "
            "gives every core its work: running serially in this worker (said once per "
            "process).",
            RuntimeWarning,
            stacklevel=4,
        )
    return True


def _thread_pool(n_workers: int) -> ThreadPoolExecutor:
    """Threads kept for later calls (starting them for every E-step of EM would cost more)."""
    pool = _THREAD_POOLS.get(n_workers)
    if pool is None:
        pool = _THREAD_POOLS[n_workers] = ThreadPoolExecutor(
            n_workers, thread_name_prefix="phmm", initializer=_mark_thread_pool
        )
    return pool


def _mark_thread_pool() -> None:
    _IN_THREAD_POOL.active = True


def _gather(executor, function, shared, items, slices, bar):
    """Submit one task per slice and collect the results in item order as they complete."""
    results: list = [None] * len(slices)
    pending = {
        executor.submit(run_chunk, function, shared, items[s]): k for k, s in enumerate(slices)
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
