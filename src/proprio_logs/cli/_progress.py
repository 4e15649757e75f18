"""Progress on stderr for reading recordings: a rich bar on a terminal, plain lines elsewhere
(`proprio_logs.cli._common.PlainProgress`)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from proprio_logs.cli._common import err, progress_display

if TYPE_CHECKING:
    from proprio_logs.ingest.recording import Progress as ReadProgress


class Tracker:
    """What `progress_bar` yields: ``advance(name)`` after each file, ``reading(name)`` for the
    ``progress(done, total)`` callback of one file's decoding pass."""

    def __init__(self, progress: Any, task: Any) -> None:
        self._progress, self._task = progress, task

    def advance(self, name: str) -> None:
        if self._task is not None:
            self._progress.update(self._task, advance=1, description=name)

    def reading(self, name: str) -> ReadProgress:
        task = None
        finished = False

        def update(done: int, total: int | None) -> None:
            nonlocal task, finished
            if finished:  # the reader reports its end once more after reaching the total
                return
            if task is None:
                task = self._progress.add_task(f"reading {name}", total=total, what="messages")
            self._progress.update(task, completed=done, total=total)
            if total is not None and done >= total:
                self._progress.remove_task(task)
                finished = True

        return update


@contextmanager
def progress_bar(n: int, what: str) -> Iterator[Tracker]:
    """Progress on stderr: messages decoded per file, files done of ``n``. A rich bar (gone when
    done) on a terminal; occasional plain lines otherwise (`PlainProgress`)."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    with progress_display(
        err, TextColumn("[bold]{task.description}[/]"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[what]}"), TimeElapsedColumn(), transient=True,
    ) as progress:
        task = progress.add_task(what, total=n, what="recordings") if n > 1 else None
        yield Tracker(progress, task)
