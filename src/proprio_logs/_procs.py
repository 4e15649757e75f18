"""Worker processes on a small machine: N processes on N cores, not N thread pools of N threads."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "POLARS_MAX_THREADS")


@contextmanager
def one_thread_each() -> Iterator[None]:
    """Processes spawned inside get one compute thread each (unless the user set the variables),
    as Ray's workers get OMP_NUM_THREADS=1. The driver's own libraries are loaded already and
    keep theirs. Used by the fleet's workers and by training's parallel reading (`worker_pool`)."""
    added = [v for v in THREAD_VARS if v not in os.environ]
    os.environ.update({v: "1" for v in added})
    try:
        yield
    finally:
        for v in added:
            os.environ.pop(v, None)


@contextmanager
def worker_pool(workers: int, initializer: Callable[[], None] | None = None) -> Iterator[ProcessPoolExecutor]:
    """The one process pool of the fleet's local runner and of `proprio_logs.api.load_frames`:
    ``workers`` processes, spawned (not forked: they inherit no threads or sessions) with one
    compute thread each (`one_thread_each`, kept while the pool starts them on demand). The
    block's end waits for the work submitted; an error leaving it cancels what has not started."""
    with one_thread_each():
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=initializer)
        try:
            yield pool
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
