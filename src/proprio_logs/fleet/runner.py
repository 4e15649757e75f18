"""Where the recordings of a job run: in this process, in local worker processes, or on Ray.

Every runner calls ``on_result`` on the driver as each recording finishes (any order) and
returns the results in input order. Workers import `proprio_logs.fleet.jobs` once and keep
their model (`proprio_logs.fleet.cache`) for every recording they run.

Interrupts: Ctrl-C (a `KeyboardInterrupt` in the driver; the CLI makes SIGTERM one too) stops
the job at once. Recordings not finished are ``cancelled`` results; local workers are sent
SIGTERM, which unwinds the recording they run (its part's temporary file is removed, a part is
never half-written) and ends them, and are killed after `STOP_S`; Ray tasks are cancelled.
Workers ignore SIGINT: a terminal sends Ctrl-C to every process of the job, and only the driver
decides what stops.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from proprio_logs.api import worker_pool
from proprio_logs.errors import ProprioLogsError, one_line
from proprio_logs.fleet.jobs import run_job
from proprio_logs.fleet.spec import JobResult, JobSpec, RecordingInput, Status

OnResult = Callable[[JobResult], None]

STOP_S = 1.5
"""Seconds a local worker has to unwind its recording after SIGTERM before it is killed."""


class FleetError(ProprioLogsError):
    """The job cannot run where it was asked to (Ray missing or unreachable, bad --workers)."""


class _Stopped(BaseException):
    """Raised in a worker by the driver's SIGTERM: unwinds the recording being run."""


_running = False
"""In a worker: whether a recording is being run (SIGTERM then unwinds it; otherwise exits)."""


def _stop(signum: int, frame: object) -> None:
    if _running:
        raise _Stopped
    os._exit(128 + signum)


def _worker_init() -> None:
    """Pool initializer: SIGINT ignored and SIGTERM unwinding (see the module's docstring); and a
    worker whose driver died (killed, crashed) exits instead of waiting forever for work (a
    spawned worker holds its queue's write end too, so it never sees EOF). A part it was writing
    is left as a temporary file only, never as a partial part."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(3)

    threading.Thread(target=watch, name="proprio-logs-orphan-watch", daemon=True).start()


def _work(spec: JobSpec, rec: RecordingInput) -> JobResult:
    """`run_job` in a worker; the driver's SIGTERM ends the process once the recording unwound."""
    global _running
    _running = True
    try:
        return run_job(spec, rec)
    except _Stopped:
        os._exit(128 + signal.SIGTERM)
    finally:
        _running = False


def _lost(rec: RecordingInput, why: str) -> JobResult:
    return JobResult(rec.id, str(rec.path), Status.ERROR, error=why)


def cancelled(rec: RecordingInput) -> JobResult:
    """The result of a recording the interrupted job did not finish."""
    return JobResult(rec.id, str(rec.path), Status.CANCELLED)


@contextlib.contextmanager
def _no_sigint() -> Iterator[None]:
    """SIGINT held back while worker processes start: they inherit the mask, so a Ctrl-C before
    their initializer runs cannot print a traceback from each; the driver gets it afterwards."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what is queued and end every worker: SIGTERM, then SIGKILL after `STOP_S`
    (Python 3.14's ``terminate_workers``, by hand)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(OSError, ValueError):
            p.terminate()
    deadline = time.monotonic() + STOP_S
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
    for p in procs:
        if p.is_alive():
            p.kill()
            p.join()


def run_local(
    spec: JobSpec, recs: Sequence[RecordingInput], *, workers: int | None = None, on_result: OnResult | None = None
) -> list[JobResult]:
    """``workers`` processes (default ``os.cpu_count()``); one worker or one recording runs here,
    in this process, else in `worker_pool`'s spawned processes. A `KeyboardInterrupt` stops the
    job: the recordings not finished are ``cancelled``."""
    n = min(workers or os.cpu_count() or 1, len(recs))
    if workers is not None and workers < 1:
        raise FleetError(f"workers must be at least 1, got {workers}.", param="workers")
    results: dict[str, JobResult] = {}

    def done(r: JobResult) -> None:
        results[r.recording] = r
        if on_result:
            on_result(r)

    try:
        if n <= 1:
            for rec in recs:
                done(run_job(spec, rec))
        else:
            _pool(spec, recs, n, done)
    except KeyboardInterrupt:
        pass
    return [results.get(r.id) or cancelled(r) for r in recs]


def _pool(spec: JobSpec, recs: Sequence[RecordingInput], n: int, done: OnResult) -> None:
    with worker_pool(n, initializer=_worker_init) as pool:
        try:
            with _no_sigint():
                futures = {pool.submit(_work, spec, rec): rec for rec in recs}
            for fut in as_completed(futures):
                rec = futures[fut]
                try:
                    done(fut.result())
                except BrokenProcessPool as e:  # a worker died (killed, out of memory): its recordings fail
                    done(_lost(rec, f"the worker process running it died ({one_line(e)}); rerun to retry it."))
        except KeyboardInterrupt:
            _stop_workers(pool)
            raise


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
    """Ray core tasks, one per recording, at most twice the cluster's CPUs in flight (a
    `KeyboardInterrupt` cancels those in flight: ``cancelled`` results). Ray reuses
    its worker processes across tasks, so each keeps its model in `proprio_logs.fleet.cache`.
    ``address``: ``auto`` (``RAY_ADDRESS`` or a running local cluster), ``local`` (start one with
    ``workers`` CPUs, shut down afterwards) or a cluster address."""
    started = _ray_init(address, workers)
    import ray

    results: dict[str, JobResult] = {}
    pending: dict = {}
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_job)
        limit = max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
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
    except KeyboardInterrupt:
        for ref in pending:  # force: the task's worker process ends (a part is written whole or not at all)
            with contextlib.suppress(Exception):
                ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()
    return [results.get(r.id) or cancelled(r) for r in recs]
