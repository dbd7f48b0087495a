"""Run independent tasks serially, on local threads or processes, or on a Dask cluster, in order.

One function, :func:`map_ordered`, so that the grid harness, the Monte Carlo sweeps and the
frequency solves of a sparse plant (:class:`morbench.plants.SparsePlant`, threads: LAPACK
releases the GIL) share the executors.  Results come back in task order whatever the
executor, so tables built from them are identical (tested byte for byte).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

from morbench.core.errors import MorbenchError
from morbench.core.limits import available_cores, worker_count

__all__ = ["default_workers", "map_ordered"]

T = TypeVar("T")
R = TypeVar("R")


def default_workers() -> int:
    """The number of cores this process may use."""
    return available_cores()


def _progress(total: int, desc: str, quiet: bool) -> Any:
    from tqdm import tqdm

    # shown only when the run takes more than a second, on stderr, never in --json output
    return tqdm(total=total, desc=desc, delay=1.0, disable=quiet or total <= 1,
                file=sys.stderr, leave=False)


def _dask_client(address: str) -> Any:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise MorbenchError(
            "--dask needs dask.distributed: pip install 'dask[distributed]'"
        ) from None
    if address == "local":
        cluster = LocalCluster(n_workers=default_workers(), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        return Client(cluster), cluster
    try:
        return Client(address, timeout=10), None
    except OSError as e:
        raise MorbenchError(f"cannot reach the Dask scheduler at {address}: {e}") from None


def map_ordered(
    fn: Callable[[T], R],
    tasks: Sequence[T] | Iterable[T],
    *,
    workers: int | None = 1,
    dask: str | None = None,
    quiet: bool = True,
    desc: str = "morbench",
    threads: bool = False,
) -> list[R]:
    """``[fn(t) for t in tasks]``, computed serially, on ``workers`` processes, or on Dask.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled for the workers).
    workers : int or None
        1 (default): in this process.  N > 1: a ``ProcessPoolExecutor`` of N processes
        (``None``: one per core; processes beyond the cores are capped at them).
    dask : str, optional
        A scheduler address, or ``"local"`` for a ``LocalCluster`` with one process per core.
    quiet : bool
        No progress bar (the bar goes to stderr and appears only after one second).
    threads : bool
        With ``workers`` > 1, a ``ThreadPoolExecutor`` instead of processes (for tasks that
        release the GIL, e.g. LAPACK solves; ``fn`` need not pickle).
    """
    tasks = list(tasks)
    bar = _progress(len(tasks), desc, quiet)
    try:
        if dask:
            client, cluster = _dask_client(dask)
            try:
                futures = client.map(fn, tasks, pure=False)
                from distributed import as_completed

                for _ in as_completed(futures):
                    bar.update(1)
                return client.gather(futures)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        # processes are capped at the cores (morbench.core.limits: each one imports the stack);
        # threads share this process' memory
        n = (worker_count(workers) if not threads else
             default_workers() if workers is None else int(workers))
        if n < 1:
            raise MorbenchError(f"--workers must be at least 1, got {n}")
        if n == 1 or len(tasks) <= 1:
            out = []
            for t in tasks:
                out.append(fn(t))
                bar.update(1)
            return out
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

        # forkserver: no inherited BLAS thread state or locks from this process
        pool = (ThreadPoolExecutor(max_workers=n) if threads else
                ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("forkserver")))
        with pool as ex:
            futures = [ex.submit(fn, t) for t in tasks]
            out = []
            for f in futures:
                out.append(f.result())
                bar.update(1)
            return out
    finally:
        bar.close()
