"""Where the recordings of a job run: in this process, in local worker processes, or on Ray.

Every runner calls ``on_result`` on the driver as each recording finishes (any order) and
returns the results in input order. Workers import `proprio_logs.fleet.jobs` once and keep
their model (`proprio_logs.fleet.cache`) for every recording they run.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from proprio_logs.api import one_thread_each
from proprio_logs.errors import ProprioLogsError, one_line
from proprio_logs.fleet.jobs import run_job
from proprio_logs.fleet.spec import JobResult, JobSpec, RecordingInput, Status

OnResult = Callable[[JobResult], None]


class FleetError(ProprioLogsError):
    """The job cannot run where it was asked to (Ray missing or unreachable, bad --workers)."""


def _orphan_watch() -> None:
    """Pool initializer: a worker whose driver died (killed, crashed) exits instead of waiting
    forever for work (a spawned worker holds its queue's write end too, so it never sees EOF).
    A part it was writing is left as a temporary file only, never as a partial part."""
    import threading
    import time

    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(3)

    threading.Thread(target=watch, name="proprio-logs-orphan-watch", daemon=True).start()


def _lost(rec: RecordingInput, why: str) -> JobResult:
    return JobResult(rec.id, str(rec.path), Status.ERROR, error=why)


def run_local(
    spec: JobSpec, recs: Sequence[RecordingInput], *, workers: int | None = None, on_result: OnResult | None = None
) -> list[JobResult]:
    """``workers`` processes (default ``os.cpu_count()``); one worker or one recording runs here,
    in this process. Processes are spawned (not forked) so they inherit no threads or sessions."""
    import multiprocessing

    n = min(workers or os.cpu_count() or 1, len(recs))
    if workers is not None and workers < 1:
        raise FleetError(f"workers must be at least 1, got {workers}.", param="workers")
    results: dict[str, JobResult] = {}

    def done(r: JobResult) -> None:
        results[r.recording] = r
        if on_result:
            on_result(r)

    if n <= 1:
        for rec in recs:
            done(run_job(spec, rec))
        return [results[r.id] for r in recs]
    with (
        one_thread_each(),
        ProcessPoolExecutor(
            max_workers=n, mp_context=multiprocessing.get_context("spawn"), initializer=_orphan_watch
        ) as pool,
    ):
        futures = {pool.submit(run_job, spec, rec): rec for rec in recs}
        for fut in as_completed(futures):
            rec = futures[fut]
            try:
                done(fut.result())
            except BrokenProcessPool as e:  # a worker died (killed, out of memory): its recordings fail
                done(_lost(rec, f"the worker process running it died ({one_line(e)}); rerun to retry it."))
    return [results[r.id] for r in recs]


def _ray_init(address: str, workers: int | None) -> bool:
    """Connect (or, for ``local``, start a throwaway cluster); True if this call started Ray."""
    try:
        import ray
    except ImportError as err:
        raise FleetError(
            "ray needs the ray package; install it with: pip install 'proprio-logs[fleet]'.", param="ray"
        ) from err
    if ray.is_initialized():
        return False
    kw: dict[str, Any] = {
        "include_dashboard": False,
        "log_to_driver": False,
        "logging_level": "WARNING",
        "configure_logging": True,
    }
    try:
        if address == "local":
            ray.init(num_cpus=workers or os.cpu_count(), **kw)
        else:
            ray.init(address=address, **kw)
    except (ConnectionError, RuntimeError, ValueError) as err:
        raise FleetError(
            f"Cannot reach a Ray cluster at {address!r} ({one_line(err)}); start one with 'ray start --head', "
            "pass its address, or use --ray local for a throwaway one on this machine."
        ) from err
    return True


def run_ray(
    spec: JobSpec,
    recs: Sequence[RecordingInput],
    *,
    address: str = "auto",
    workers: int | None = None,
    on_result: OnResult | None = None,
) -> list[JobResult]:
    """Ray core tasks, one per recording, at most twice the cluster's CPUs in flight. Ray reuses
    its worker processes across tasks, so each keeps its model in `proprio_logs.fleet.cache`.
    ``address``: ``auto`` (``RAY_ADDRESS`` or a running local cluster), ``local`` (start one with
    ``workers`` CPUs, shut down afterwards) or a cluster address."""
    started = _ray_init(address, workers)
    import ray

    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_job)
        limit = max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        results: dict[str, JobResult] = {}
        pending: dict = {}
        todo = list(recs)
        while todo or pending:
            while todo and len(pending) < limit:
                rec = todo.pop(0)
                pending[task.remote(spec, rec)] = rec
            ready, _ = ray.wait(list(pending), num_returns=1)
            rec = pending.pop(ready[0])
            try:
                r = ray.get(ready[0])
            except ray.exceptions.RayError as e:  # the worker died, or the task could not run
                r = _lost(rec, f"Ray could not run it ({type(e).__name__}: {one_line(e)[:300]}); rerun to retry it.")
            results[rec.id] = r
            if on_result:
                on_result(r)
        return [results[r.id] for r in recs]
    finally:
        if started:
            ray.shutdown()
