"""The shared object of a call (the models), sent to each worker process once per lifetime.

The calling process pickles the shared object at every call (0.7 ms for a
pair of paper-protocol models, 2.9 MB) and compares the bytes with those it
already published: equal bytes keep their token, so a worker that has the
object does not read it again; new bytes get a new token and are written
once to a file in a folder of this process (removed at exit). A task carries
only the token and the file's path; each worker keeps the last
:data:`KEPT` objects it read, by token. A worker started later (one that
replaced a killed worker, or after the pool stopped idle workers) reads the
file again, so nothing depends on which workers saw the object before.
Dask workers keep their shared objects the same way
(:mod:`parametric_hmm.execution.cluster`). Pickle is used only for this
transport between the library's own processes.
"""

from __future__ import annotations

import atexit
import os
import pickle
import shutil
import tempfile
import uuid
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

__all__ = ["KEPT", "SharedRef", "kept", "publish", "resolve"]

KEPT = 4
"""Shared objects kept by the calling process (files) and by each worker (objects)."""

_PUBLISHED: OrderedDict[str, tuple[bytes, str]] = OrderedDict()
_FOLDER: list[str] = []
_WORKER_CACHE: OrderedDict[str, Any] = OrderedDict()


class SharedRef:
    """What a task carries instead of the shared object: its token and its file."""

    __slots__ = ("path", "token")

    def __init__(self, token: str, path: str):
        self.token = token
        self.path = path

    def __getstate__(self):
        return (self.token, self.path)

    def __setstate__(self, state):
        self.token, self.path = state


def publish(shared: Any) -> SharedRef:
    """The reference that workers resolve to ``shared`` (written to a file if new)."""
    data = pickle.dumps(shared, pickle.HIGHEST_PROTOCOL)
    for token, (known, path) in _PUBLISHED.items():
        if known == data:
            _PUBLISHED.move_to_end(token)
            return SharedRef(token, path)
    token = uuid.uuid4().hex
    path = os.path.join(_folder(), f"{token}.pickle")
    with open(path, "wb") as file:
        file.write(data)
    _PUBLISHED[token] = (data, path)
    while len(_PUBLISHED) > KEPT:
        _, (_, old) = _PUBLISHED.popitem(last=False)
        os.unlink(old)
    return SharedRef(token, path)


def resolve(ref: SharedRef) -> Any:
    """In a worker: the shared object of ``ref``, read from its file the first time."""
    return kept(ref.token, lambda: _read(ref.path))


def kept(token: str, fetch: Callable[[], bytes]) -> Any:
    """In a worker: the object of ``token``, unpickled from ``fetch()`` the first time."""
    if token in _WORKER_CACHE:
        _WORKER_CACHE.move_to_end(token)
        return _WORKER_CACHE[token]
    shared = pickle.loads(fetch())
    _WORKER_CACHE[token] = shared
    while len(_WORKER_CACHE) > KEPT:
        _WORKER_CACHE.popitem(last=False)
    return shared


def _read(path: str) -> bytes:
    with open(path, "rb") as file:
        return file.read()


def _folder() -> str:
    if not _FOLDER:
        _FOLDER.append(tempfile.mkdtemp(prefix="phmm-shared-"))
        atexit.register(shutil.rmtree, _FOLDER[0], True)
    return _FOLDER[0]
