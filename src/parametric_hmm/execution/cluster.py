"""Recognition, training and benchmark folds on a Dask cluster.

Needs the extra ``pip install "parametric-hmm[dask]"`` (``dask[distributed]``),
imported only when a client is given. The library does not schedule anything
itself: :func:`map_chunks_on_cluster` hands Dask

* the shared object (the models) **once per client**, as the result of one
  task of its own that every chunk depends on, so a task carries only a
  reference to it. The client keeps that task for later calls with the same
  object (the same pickled bytes; the last :data:`KEPT` objects), and its
  result is replicated to every worker, so that the scheduler spreads the
  chunks over all workers instead of sending them where the only copy lies.
  It is a task, not scattered data, because Dask recomputes a task whose
  result was lost with its workers but not scattered data: with
  ``client.scatter`` a worker killed at the wrong moment took the only copy
  and failed the whole call;
* one task per chunk of items, the chunks sized for the cluster
  (:data:`TASKS_PER_THREAD` per worker thread, at most
  :data:`MAX_TASK_BYTES` of arrays each); arrays travel inside their task,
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
import uuid
import weakref
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from .shared import KEPT
from .tasks import checked_chunk, progress_bar, run_chunk

__all__ = [
    "CONNECT_TIMEOUT",
    "MAX_TASK_BYTES",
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

_SHARED_ON: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""client -> {digest of the pickled shared object: its future}, the last KEPT."""

CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a scheduler before giving up (:func:`connect`)."""


def task_chunk_size(n_items: int, n_threads: int, item_bytes: float = 0.0) -> int:
    """Items per task for ``n_items`` on a cluster of ``n_threads`` worker threads.

    :data:`TASKS_PER_THREAD` tasks per thread, fewer items where the
    ``item_bytes`` (mean array bytes per item) would exceed :data:`MAX_TASK_BYTES`.
    """
    size = math.ceil(n_items / (TASKS_PER_THREAD * max(1, n_threads)))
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
        chunk_size = task_chunk_size(len(items), n_threads, _mean_array_bytes(items))
    elif isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive number of items, got {chunk_size!r}.")
    starts = range(0, len(items), chunk_size)
    name = f"{description or 'phmm'}-{uuid.uuid4().hex[:12]}"
    shared_future = _shared_on(client, shared)
    futures = [
        client.submit(
            run_chunk,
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
    try:
        with progress_bar(len(items), progress, description) as bar:
            for future in as_completed(futures):
                k = index[future.key]
                expected = len(items[starts[k] : starts[k] + chunk_size])
                results[k] = checked_chunk(future.result(), expected)
                bar.update(expected)
    finally:
        client.cancel(futures)
    return [r for chunk in results for r in chunk]


def _shared_on(client, shared: Any):
    """The future of ``shared`` on the cluster of ``client``, submitted once and replicated."""
    data = pickle.dumps(shared, pickle.HIGHEST_PROTOCOL)
    digest = hashlib.blake2b(data, digest_size=16).hexdigest()
    known = _SHARED_ON.setdefault(client, {})
    future = known.pop(digest, None)
    if future is None or future.status not in ("pending", "finished"):
        future = client.submit(_the_shared_object, data, key=f"phmm-shared-{digest}", pure=False)
        with contextlib.suppress(Exception):
            # Copies on every worker; a copy lost with its worker is rebuilt from the task.
            client.replicate([future])
    known[digest] = future
    while len(known) > KEPT:
        known.pop(next(iter(known))).release()
    return future


def _the_shared_object(data: bytes) -> Any:
    """The task whose result is the shared object (recomputed by Dask if its workers are lost)."""
    return pickle.loads(data)


@contextlib.contextmanager
def connect(scheduler: str, *, timeout: float = CONNECT_TIMEOUT) -> Iterator:
    """A Dask client on ``scheduler``, closed (with its local cluster) on exit.

    Parameters
    ----------
    scheduler : str
        ``"local:N"`` starts a :class:`~distributed.LocalCluster` of N worker
        processes with one thread each on this machine, listening on the
        loopback interface only (``"local"``: one per core); anything else
        is the address of a running scheduler, such as ``"tcp://host:8786"``.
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
        n_workers = _local_workers(scheduler)
        # Loopback only, and any free port for the dashboard (the default
        # 8787 may be taken by another cluster on the machine).
        with LocalCluster(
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
