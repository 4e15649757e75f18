"""Worker processes on a small machine: N processes on N cores, not N thread pools of N threads."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "POLARS_MAX_THREADS")


@contextmanager
def one_thread_each() -> Iterator[None]:
    """Processes spawned inside get one compute thread each (unless the user set the variables),
    as Ray's workers get OMP_NUM_THREADS=1. The driver's own libraries are loaded already and
    keep theirs. Used by the fleet's workers and by training's parallel reading."""
    added = [v for v in THREAD_VARS if v not in os.environ]
    os.environ.update({v: "1" for v in added})
    try:
        yield
    finally:
        for v in added:
            os.environ.pop(v, None)
