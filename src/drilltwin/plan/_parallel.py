"""Run independent tasks on local processes or on a dask.distributed cluster, results in task
order (so that the outcome never depends on where or in which order the tasks ran)."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")


def run_tasks(fn: Callable[[T], R], tasks: Sequence[T], *, workers: int | None = None, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[R]:
    """[fn(t) for t in tasks], computed on `workers` local processes (default: all cores; 1:
    in this process) or on the dask scheduler at `scheduler` ('tcp://host:port');
    progress(done, total) after each task."""
    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers!r}: must be >= 1")
    total = len(tasks)
    results: list = [None] * total

    def finished(k: int) -> None:
        if progress:
            progress(k, total)

    if scheduler:
        from dask.distributed import as_completed as dask_completed

        from ..sim.cluster import dask_client

        with dask_client(scheduler) as client:
            futures = {client.submit(fn, t, pure=False): i for i, t in enumerate(tasks)}
            for k, fut in enumerate(dask_completed(futures), 1):
                results[futures[fut]] = fut.result()
                finished(k)
        return results
    n = min(workers or os.cpu_count() or 1, max(total, 1))
    if n == 1:
        for k, t in enumerate(tasks, 1):
            results[k - 1] = fn(t)
            finished(k)
        return results
    with ProcessPoolExecutor(max_workers=n) as pool:
        futures = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        for k, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            finished(k)
    return results
