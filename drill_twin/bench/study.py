"""The study benchmark: a 3 000-cell study (150 s per cell) on the local pool and on a two-worker Dask
LocalCluster (a real scheduler and two worker processes on this machine), timed end to end."""
from __future__ import annotations

import time

from ..study.command import run_study
from ..study.spec import StudySpec, parse

BENCH = {'study': {'name': 'bench3000', 'duration_s': 150.0, 'omega_ref': {'start': 0.5, 'stop': 15.0, 'step': 0.5},
                   't_d_scale': [0.7, 0.85, 1.0, 1.15, 1.3], 'controller': ['pi', 'soft_torque', 'z_torque', 'lqr'],
                   'compensator': ['observer'], 'friction_model_scale': [0.7, 0.85, 1.0, 1.15, 1.3],
                   'noise': [True]}}


def spec() -> StudySpec:
    return parse(BENCH)


def bench_local(s: StudySpec, workers: int = 2) -> float:
    start = time.monotonic()
    run_study(s, workers=workers)
    return time.monotonic() - start


def bench_dask(s: StudySpec, workers: int = 2) -> tuple[float, float]:
    """(seconds for the study, seconds to start the cluster) on a LocalCluster of ``workers`` processes."""
    from ..study.cluster import local_cluster
    start = time.monotonic()
    with local_cluster(workers) as cluster:
        up = time.monotonic() - start
        start = time.monotonic()
        run_study(s, scheduler=cluster.scheduler_address)
        return time.monotonic() - start, up


def main() -> None:
    s = spec()
    local = bench_local(s)
    print(f'study, {s.size} cells of 150 s, local pool (2 processes)   {local:6.1f} s')
    dask, up = bench_dask(s)
    print(f'study, {s.size} cells of 150 s, Dask LocalCluster (2 workers) {dask:6.1f} s '
          f'({dask / local:.2f}x the local pool; cluster start-up {up:.1f} s not counted)')
