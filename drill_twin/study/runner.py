"""Where a study's cells run: this machine's cores (a process pool) or a Dask cluster (``distributed``),
in batches; the rows come back in cell order, so both give the same table."""
from __future__ import annotations

import os
import re
import signal
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Iterable

from .cells import run_cells
from .spec import Cell, StudySpec

Progress = Callable[[int, int], None]
SCHEDULER_TIMEOUT_S = 5.0    # connecting to a Dask scheduler: an address that does not answer is refused by then
SCHEDULER = re.compile(r'(tcp|tls|ucx|inproc)://[^\s/]+')


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: the pending cells were cancelled; ``rows`` holds the finished ones."""

    def __init__(self, rows: list[dict[str, Any]]) -> None:
        super().__init__()
        self.rows = rows


def check_scheduler(address: str) -> str:
    """A Dask scheduler address such as tcp://host:8786 (ValueError otherwise)."""
    if not SCHEDULER.fullmatch(address or ''):
        raise ValueError(f'{address}: not a scheduler address (expected e.g. tcp://host:8786)')
    return address


def batches(cells: list[Cell], size: int) -> list[list[Cell]]:
    return [cells[i:i + size] for i in range(0, len(cells), size)]


def batch_size(n_cells: int, workers: int) -> int:
    """About 8 batches per worker (load balance) of at most 64 cells (progress, memory)."""
    return max(1, min(64, n_cells // max(1, 8 * workers) or 1))


def _warm() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's: it cancels and stops the pool
    from ..core.twin import warm_up
    from ..core.schedule import compiled_loop
    from ..core.wiring import TWIN
    warm_up()
    compiled_loop(TWIN)


def run_local(spec: StudySpec, cells: list[Cell], workers: int | None = None,
              progress: Progress | None = None) -> list[dict[str, Any]]:
    """The cells on a local process pool of ``workers`` processes (default: every core)."""
    workers = workers or os.cpu_count() or 1
    work = batches(cells, batch_size(len(cells), workers))
    rows: list[dict[str, Any]] = []
    if workers == 1:
        return _collect((run_cells(spec, b) for b in work), len(cells), progress, rows)
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_warm)
    try:
        futures = [pool.submit(run_cells, spec, b) for b in work]
        return _collect((f.result() for f in as_completed(futures)), len(cells), progress, rows)
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        for p in list((getattr(pool, '_processes', None) or {}).values()):
            p.terminate()   # a running batch would take minutes: its cells are not finished
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(spec: StudySpec, cells: list[Cell], scheduler: Any, progress: Progress | None = None) -> list[dict[str, Any]]:
    """The cells on a Dask cluster: ``scheduler`` is its address ('tcp://host:8786') or a distributed.Client."""
    from distributed import Client, as_completed as dask_completed
    client = scheduler if isinstance(scheduler, Client) else \
        Client(check_scheduler(scheduler), timeout=SCHEDULER_TIMEOUT_S)
    futures: list[Any] = []
    try:
        workers = max(1, len(client.scheduler_info().get('workers', {})))
        work = batches(cells, batch_size(len(cells), workers))
        futures = [client.submit(run_cells, spec, b, pure=False) for b in work]
        return _collect((f.result() for f in dask_completed(futures)), len(cells), progress, [])
    except KeyboardInterrupt:
        client.cancel(futures)
        raise
    finally:
        if client is not scheduler:
            client.close()


def _collect(results: Iterable[list[dict[str, Any]]], total: int, progress: Progress | None,
             rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every row, in cell order; on Ctrl-C StudyInterrupted with the rows finished so far."""
    try:
        for batch in results:
            rows.extend(batch)
            if progress is not None:
                progress(len(rows), total)
    except KeyboardInterrupt:
        raise StudyInterrupted(sorted(rows, key=lambda r: r['cell'])) from None
    return sorted(rows, key=lambda r: r['cell'])


class Bar:
    """A one-line progress bar on stderr (redrawn at most 10 times a second, always at the end)."""

    def __init__(self, label: str, stream=sys.stderr) -> None:
        self.label, self.stream, self.start, self.last = label, stream, time.monotonic(), 0.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.last < 0.1:
            return
        self.last = now
        width = 30
        filled = int(width * done / max(1, total))
        rate = done / max(1e-9, now - self.start)
        eta = (total - done) / rate if rate > 0 else float('inf')
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} cells, "
                          f"{now - self.start:5.1f} s, eta {eta:5.1f} s")
        if done >= total:
            self.stream.write('\n')
        self.stream.flush()
