"""A Dask cluster on this machine (a scheduler and worker processes, one thread each) that closes
quietly: its workers leave before the scheduler does. Closing both at once, as
``with LocalCluster(...)`` does, a worker's heartbeat may reach the scheduler just closed and the worker
logs a CommClosedError traceback (harmless; distributed's own, dask/distributed#7192)."""
from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Any, Iterator

WORKERS_LEAVE_S = 30.0   # at most this long for the workers to leave before the scheduler closes anyway


@contextmanager
def local_cluster(workers: int = 2) -> Iterator[Any]:
    """A ``distributed.LocalCluster`` of ``workers`` processes, no dashboard, on a free port."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_port=0) as cluster:
        yield cluster
        cluster.scale(0)   # (after the block ended without an error: a failed cluster closes as it is)
        end = time.monotonic() + WORKERS_LEAVE_S
        while cluster.scheduler_info.get('workers') and time.monotonic() < end:
            time.sleep(0.05)
