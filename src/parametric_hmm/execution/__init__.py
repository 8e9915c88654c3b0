"""Where work runs: threads or processes on this machine, or a Dask cluster."""

from .cluster import connect, map_chunks_on_cluster
from .local import PREFER, Each, effective_n_jobs, map_chunks, shutdown

__all__ = [
    "PREFER",
    "Each",
    "connect",
    "effective_n_jobs",
    "map_chunks",
    "map_chunks_on_cluster",
    "shutdown",
]
