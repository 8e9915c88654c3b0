"""What local and Dask execution share: running one chunk, checking it, and a progress bar."""

from __future__ import annotations

CHUNKS_PER_WORKER = 8
"""Chunks per local worker (at most, for processes): enough to balance uneven
items, few enough that per-chunk costs (a hand-off of 0.2-0.3 ms) stay small."""


def run_chunk(function, shared, chunk):
    """One task: ``function(shared, chunk)``."""
    return function(shared, chunk)


def checked_chunk(results, expected: int) -> list:
    """The results of one chunk as a list, refused unless there is one per item."""
    results = list(results)
    if len(results) != expected:
        raise RuntimeError(
            f"a chunk of {expected} items returned {len(results)} results; the chunk "
            "function must return one result per item."
        )
    return results


class _NoBar:
    def update(self, n):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def progress_bar(total: int, enabled: bool, description: str):
    """A tqdm bar over ``total`` items when ``enabled``, else a bar that does nothing."""
    if not enabled:
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=description or None, unit="item")
