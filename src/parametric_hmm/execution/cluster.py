"""Recognition, training and benchmark folds on a Dask cluster.

Needs the extra ``pip install "parametric-hmm[dask]"`` (``dask[distributed]``),
imported only when a client is given. The library does not schedule anything
itself: :func:`map_chunks_on_cluster` hands Dask

* the shared object (the models) pickled **once per client**, as the
  result of one task of its own that every chunk depends on, so a task
  carries only a reference to it. The client keeps that task for later
  calls with the same object (the same bytes; the last
  :data:`~parametric_hmm.execution.shared.KEPT` objects), and each worker
  unpickles it once and keeps the object. Its result declares itself small
  to the scheduler, so the chunks are spread by load over all workers
  instead of being sent where the only copy lies; a worker fetches the bytes
  when it lacks them (Dask's memory manager may drop extra copies between
  calls). It is a task, not scattered data, because Dask recomputes a task
  whose result was lost with its worker, but not scattered data: with
  ``client.scatter`` a worker killed at the wrong moment took the only copy
  and failed the whole call;
* one task per chunk of items, the chunks sized for the cluster
  (:data:`TASKS_PER_THREAD` per worker thread, at most
  :data:`MAX_TASK_BYTES` of arrays each, and, once a call of the same
  function has measured the seconds per item on the workers, at least
  :data:`MIN_TASK_SECONDS` of work each, so that the scheduler's per-task
  cost stays under a tenth of the work); arrays travel inside their task,
  so the scheduler can rerun a task whose worker was lost (Dask retries it on
  another worker, up to ``distributed.scheduler.allowed-failures`` times), and
  items given as paths are read on the workers from shared storage, so the
  data never passes through the client.

Results come back in the order of the items, each exactly once, whichever
worker computed it and however often; they are identical to the local run
(same code, same inputs). :func:`connect` opens a client on an existing
scheduler or on a :class:`~distributed.LocalCluster` (``"local:N"``) and
fails fast, with a message that says what to do, when the scheduler cannot
be reached.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import math
import pickle
import time
import uuid
import weakref
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from .shared import KEPT, kept
from .tasks import checked_chunk, progress_bar

__all__ = [
    "CONNECT_TIMEOUT",
    "KEEP_MALLOC_DEFAULTS",
    "MAX_TASK_BYTES",
    "MIN_TASK_SECONDS",
    "TASKS_PER_THREAD",
    "connect",
    "map_chunks_on_cluster",
    "task_chunk_size",
]

TASKS_PER_THREAD = 4
"""Tasks per worker thread: enough that a slow or lost worker's share is
rebalanced, few enough that Dask's per-task cost (about a millisecond of
scheduling, plus the task's bytes) stays small beside the work."""

MAX_TASK_BYTES = 4_000_000
"""Largest array payload of one task (bytes); keeps every task well below
Dask's large-graph warning and the scheduler's memory."""

MIN_TASK_SECONDS = 0.05
"""Least work per task once the cost per item is known: ten times Dask's per-task
cost (a few milliseconds of scheduling and transfer on a loaded machine)."""

_SECONDS_PER_ITEM: dict[str, float] = {}
"""Chunk function -> seconds per item, measured on the workers by its last call."""

_SHARED_ON: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""client -> {digest of the pickled shared object: the future of its bytes}, the last KEPT."""

CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a scheduler before giving up (:func:`connect`)."""

KEEP_MALLOC_DEFAULTS = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
"""The Dask setting that :func:`connect` unsets for the workers of a local cluster."""


def task_chunk_size(
    n_items: int, n_threads: int, item_bytes: float = 0.0, item_seconds: float = 0.0
) -> int:
    """Items per task for ``n_items`` on a cluster of ``n_threads`` worker threads.

    :data:`TASKS_PER_THREAD` tasks per thread, or more items where that would
    be less than :data:`MIN_TASK_SECONDS` of work at ``item_seconds`` per item,
    and fewer items where the ``item_bytes`` (mean array bytes per item) would
    exceed :data:`MAX_TASK_BYTES`.
    """
    size = math.ceil(n_items / (TASKS_PER_THREAD * max(1, n_threads)))
    if item_seconds > 0:
        size = max(size, math.ceil(MIN_TASK_SECONDS / item_seconds))
    if item_bytes > 0:
        size = min(size, max(1, int(MAX_TASK_BYTES // item_bytes)))
    return max(1, size)


def map_chunks_on_cluster(
    client,
    function: Callable[[Any, list], list],
    items: Sequence,
    *,
    shared: Any = None,
    chunk_size: int | None = None,
    progress: bool = False,
    description: str = "",
) -> list:
    """``function(shared, chunk)`` over chunks of ``items`` on the cluster of ``client``.

    The Dask counterpart of :func:`parametric_hmm.execution.local.map_chunks`
    (which calls it when given ``client=``); the same arguments.

    Returns
    -------
    list
        One result per item, in the order of ``items``.
    """
    from distributed import as_completed

    items = list(items)
    if not items:
        return []
    n_threads = sum(client.nthreads().values())
    if n_threads == 0:
        raise RuntimeError(
            f"the Dask cluster at {client.scheduler.address} has no workers: start some "
            f"(`dask worker {client.scheduler.address}`) and try again."
        )
    if chunk_size is None:
        chunk_size = task_chunk_size(
            len(items), n_threads, _mean_array_bytes(items),
            _SECONDS_PER_ITEM.get(_name_of(function), 0.0),
        )  # fmt: skip
    elif isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive number of items, got {chunk_size!r}.")
    starts = range(0, len(items), chunk_size)
    name = f"{description or 'phmm'}-{uuid.uuid4().hex[:12]}"
    shared_future = _shared_on(client, shared)
    futures = [
        client.submit(
            _timed_chunk,
            function,
            shared_future,
            items[a : a + chunk_size],
            key=f"{name}-{k}",
            pure=False,
        )
        for k, a in enumerate(starts)
    ]
    index = {future.key: k for k, future in enumerate(futures)}
    results: list = [None] * len(futures)
    seconds = 0.0
    try:
        with progress_bar(len(items), progress, description) as bar:
            for future in as_completed(futures):
                k = index[future.key]
                expected = len(items[starts[k] : starts[k] + chunk_size])
                chunk_results, chunk_seconds = future.result()
                results[k] = checked_chunk(chunk_results, expected)
                seconds += chunk_seconds
                bar.update(expected)
    finally:
        client.cancel(futures)
    _SECONDS_PER_ITEM[_name_of(function)] = seconds / len(items)
    return [r for chunk in results for r in chunk]


def _timed_chunk(function, shared: _SharedBytes, chunk) -> tuple[list, float]:
    """One task: ``function(shared, chunk)`` and the seconds it took on its worker."""
    value = kept(shared.digest, lambda: shared.data)
    start = time.perf_counter()
    return function(value, chunk), time.perf_counter() - start


class _SharedBytes:
    """The pickled shared object, as the result of its task on the cluster.

    Its size, as the scheduler sees it, is that of its digest: the scheduler
    then places the chunks that need it by the load of the workers.
    """

    def __init__(self, digest: str, data: bytes):
        self.digest = digest
        self.data = data

    def __sizeof__(self) -> int:
        return len(self.digest)


def _name_of(function) -> str:
    """Which chunk function this is, for its cost per item (an Each by the function it maps)."""
    inner = getattr(function, "function", function)
    return f"{getattr(inner, '__module__', '')}.{getattr(inner, '__qualname__', repr(inner))}"


def _shared_on(client, shared: Any):
    """The future of ``shared`` on the cluster of ``client``, submitted once per client."""
    data = pickle.dumps(shared, pickle.HIGHEST_PROTOCOL)
    digest = hashlib.blake2b(data, digest_size=16).hexdigest()
    known = _SHARED_ON.setdefault(client, {})
    future = known.pop(digest, None)
    if future is None or future.status not in ("pending", "finished"):
        future = client.submit(_SharedBytes, digest, data, key=f"phmm-shared-{digest}", pure=False)
    known[digest] = future
    while len(known) > KEPT:
        known.pop(next(iter(known))).release()
    return future


@contextlib.contextmanager
def connect(scheduler: str, *, timeout: float = CONNECT_TIMEOUT) -> Iterator:
    """A Dask client on ``scheduler``, closed (with its local cluster) on exit.

    Parameters
    ----------
    scheduler : str
        ``"local:N"`` starts a :class:`~distributed.LocalCluster` of N worker
        processes with one thread each on this machine, listening on the
        loopback interface only (``"local"``: one per core), whose workers
        keep glibc's default malloc settings (Dask's default
        ``MALLOC_TRIM_THRESHOLD_`` slows recognition in a worker: start the
        workers of a cluster of your own with it unset, as the manual's
        cluster page shows); anything else is the address of a running
        scheduler, such as ``"tcp://host:8786"``.
    timeout : float
        Seconds to wait for the scheduler.

    Raises
    ------
    ImportError
        Without the ``dask`` extra.
    ConnectionError
        If no scheduler answers at the address within ``timeout``.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the test environment has the extra
        raise ImportError(
            'running on a Dask cluster needs the dask extra: pip install "parametric-hmm[dask]"'
        ) from None
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise ValueError(
            f"scheduler must be an address such as 'tcp://host:8786' or 'local:N', "
            f"got {scheduler!r}."
        )
    if scheduler == "local" or scheduler.startswith("local:"):
        import dask

        n_workers = _local_workers(scheduler)
        # Loopback only, and any free port for the dashboard (the default
        # 8787 may be taken by another cluster on the machine). The workers keep
        # glibc's own malloc settings: Dask's default MALLOC_TRIM_THRESHOLD_
        # (freed memory returned to the system at once, and no dynamic mmap
        # threshold) has glibc map and unmap the many short-lived arrays of a
        # recognition, which slows it markedly in a worker's task thread.
        with dask.config.set({KEEP_MALLOC_DEFAULTS: None}), LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR,
        ) as cluster, Client(cluster) as client:  # fmt: skip
            yield client
        return
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as error:
        raise ConnectionError(
            f"cannot reach a Dask scheduler at {scheduler!r} within {timeout:g} s ({error}). "
            "Check the address and that `dask scheduler` is running there, or use "
            "'local:N' for a cluster of N processes on this machine."
        ) from None
    with client:
        yield client


def _local_workers(scheduler: str) -> int | None:
    if scheduler == "local":
        return None
    text = scheduler.removeprefix("local:")
    if not text.isdigit() or int(text) < 1:
        raise ValueError(
            f"'local:N' needs a positive number of worker processes N, got {scheduler!r}."
        )
    return int(text)


def _mean_array_bytes(items: Sequence) -> float:
    sizes = [item.nbytes for item in items if isinstance(item, np.ndarray)]
    return float(np.mean(sizes)) if sizes else 0.0
