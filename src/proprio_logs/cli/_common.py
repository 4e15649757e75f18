"""What every command shares: consoles, one-line errors, exit codes."""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

import typer
from typer.exceptions import TyperException
from rich.console import Console

from proprio_logs.errors import ProprioLogsError

if TYPE_CHECKING:
    from proprio_logs.ingest.recording import Progress as ReadProgress

out = Console()
err = Console(stderr=True)

EXIT_ERROR = 2

F = TypeVar("F", bound=Callable[..., Any])


def one_line(e: BaseException) -> str:
    """An error's text as the one line the CLI prints: whitespace runs (a third-party message's
    newlines) collapsed, rich markup in it escaped (a ``[/imu]`` in a message is no closing tag)."""
    from rich.markup import escape

    return escape(" ".join(str(e).split()))


def cli_errors(fn: F) -> F:
    """Turn a `ProprioLogsError` into one line on stderr and exit status 2 (never a traceback).

    Any other exception is a bug, but still reaches the user as one line (exit 2);
    ``PROPRIO_LOGS_DEBUG=1`` re-raises it for the traceback.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except ProprioLogsError as e:
            err.print(f"[bold red]error:[/] {one_line(e)}", highlight=False, soft_wrap=True)
            raise typer.Exit(EXIT_ERROR) from None
        except (typer.Exit, typer.Abort, TyperException):  # exits and usage errors pass through
            raise
        except Exception as e:  # noqa: BLE001 (a bug must still not greet the user with a traceback)
            if os.environ.get("PROPRIO_LOGS_DEBUG"):
                raise
            err.print(
                f"[bold red]error:[/] unexpected {type(e).__name__}: {one_line(e)}. This is a bug in proprio-logs; "
                "rerun with PROPRIO_LOGS_DEBUG=1 for the traceback and report it.",
                highlight=False, soft_wrap=True,
            )
            raise typer.Exit(EXIT_ERROR) from None

    return wrapper  # type: ignore[return-value]


def not_annotated(other_s: dict[str, float], what: str) -> None:
    """One line for the time whose annotation is no class of the profile (not annotated)."""
    if other_s:
        k = 4
        names = ", ".join(f"{lab!r} {sec:.1f} s" for lab, sec in list(other_s.items())[:k])
        more = f" and {len(other_s) - k} more" if len(other_s) > k else ""
        out.print(
            f"not annotated: {sum(other_s.values()):.1f} s whose annotation is no class of the profile "
            f"({names}{more}); {what}", highlight=False, soft_wrap=True,
        )


def warn(message: str) -> None:
    from rich.markup import escape

    err.print(f"[yellow]warning:[/] {escape(message)}", highlight=False, soft_wrap=True)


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
    """Rich progress on stderr (gone when done): messages decoded per file, files done of ``n``."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("[bold]{task.description}[/]"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[what]}"), TimeElapsedColumn(), console=err, transient=True,
    ) as progress:
        task = progress.add_task(what, total=n, what="recordings") if n > 1 else None
        yield Tracker(progress, task)
