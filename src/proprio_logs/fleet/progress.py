"""One rich progress bar over a fleet job's recordings on stderr: done, failed, skipped, messages/s."""

from __future__ import annotations

import time
from types import TracebackType
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from proprio_logs.fleet.spec import JobResult, Status


class FleetProgress:
    """``with FleetProgress(console, total, "labelling") as bar: ... bar.update(result)``."""

    def __init__(self, console: Any, total: int, what: str) -> None:
        self._progress = Progress(
            TextColumn("[bold]{task.description}[/]"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[stats]}"),
            TimeElapsedColumn(),
            console=console,
            transient=True,
        )
        self._task = self._progress.add_task(what, total=total, stats="")
        self.counts = {s: 0 for s in Status}
        self.messages = 0
        self._t0 = time.perf_counter()

    def __enter__(self) -> FleetProgress:
        self._progress.__enter__()
        self._t0 = time.perf_counter()
        return self

    def __exit__(self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None) -> None:
        self._progress.__exit__(et, e, tb)

    def update(self, r: JobResult) -> None:
        self.counts[r.status] += 1
        self.messages += r.messages
        rate = self.messages / max(time.perf_counter() - self._t0, 1e-9)
        c = self.counts
        stats = (
            f"done {c[Status.OK]} · [red]failed {c[Status.ERROR]}[/] · skipped {c[Status.SKIPPED]} · {rate:,.0f} msg/s"
        )
        self._progress.update(self._task, advance=1, stats=stats)
