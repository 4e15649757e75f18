"""What every command shares: consoles, one-line errors, exit codes."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable
from typing import Any, TypeVar

import typer
from rich.console import Console, ConsoleDimensions
from typer.exceptions import TyperException

from proprio_logs.errors import ProprioLogsError

PIPE_WIDTH = 1000
"""Columns of a console writing to a pipe or file: wide enough that no table is cut with '…'."""

PLAIN_EVERY_S = 5.0
"""Seconds between the plain progress lines printed where a console is no terminal."""


class PipeAwareConsole(Console):
    """A rich console that, writing to a pipe or a file, does not cut lines at 80 columns: tables
    keep their natural width (``COLUMNS`` in the environment still sets it)."""

    @property
    def size(self) -> ConsoleDimensions:
        dims = super().size
        if self._width is None and not self.is_terminal and "COLUMNS" not in self._environ:
            return ConsoleDimensions(PIPE_WIDTH, dims.height)
        return dims

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        self._width, self._height = new_size


out = PipeAwareConsole()
err = PipeAwareConsole(stderr=True)

EXIT_ERROR = 2

F = TypeVar("F", bound=Callable[..., Any])


def one_line(e: BaseException | str) -> str:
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
            err.print(f"[bold red]error:[/] {one_line(as_flag(e))}", highlight=False, soft_wrap=True)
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


class PlainProgress:
    """What rich's ``Progress`` does on a terminal, as occasional plain lines where the console is
    none (a pipe, a file, CI logs): per task at most one line every `PLAIN_EVERY_S` seconds, and
    one when it completes (if it printed any: a job shorter than that prints nothing). The same calls as ``Progress`` (the part this CLI uses)."""

    def __init__(self, console: Console) -> None:
        self.console = console
        self._tasks: dict[int, dict[str, Any]] = {}
        self._next = 0

    def __enter__(self) -> PlainProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def add_task(self, description: str, total: float | None = None, **fields: Any) -> int:
        self._next += 1
        self._tasks[self._next] = {"description": description, "total": total, "completed": 0, "fields": fields,
                                   "start": time.monotonic(), "shown": time.monotonic(), "done": False, "lines": 0}
        return self._next

    def remove_task(self, task: int) -> None:
        self._tasks.pop(task, None)

    def update(self, task: int, *, advance: float | None = None, completed: float | None = None,
               total: float | None = None, description: str | None = None, **fields: Any) -> None:
        t = self._tasks.get(task)
        if t is None:
            return
        if total is not None:
            t["total"] = total
        if description is not None:
            t["description"] = description
        if completed is not None:
            t["completed"] = completed
        if advance is not None:
            t["completed"] += advance
        t["fields"].update(fields)
        now = time.monotonic()
        finished = t["total"] is not None and t["completed"] >= t["total"]
        if (finished and not t["done"] and t["lines"]) or (not finished and now - t["shown"] >= PLAIN_EVERY_S):
            t["shown"], t["done"] = now, finished
            t["lines"] += 1
            self._line(t, now)

    def _line(self, t: dict[str, Any], now: float) -> None:
        from rich.markup import escape

        done, total = t["completed"], t["total"]
        of = f"{done:,.0f} of {total:,.0f}" if total else f"{done:,.0f}"
        pct = f" ({100 * done / total:.0f}%)" if total else ""
        extra = " ".join(str(v) for k, v in t["fields"].items() if k != "what" and v)
        what = t["fields"].get("what", "")
        self.console.print(
            escape(f"{t['description']}: {of} {what}{pct}, {now - t['start']:.0f} s" + (f"; {extra}" if extra else "")),
            highlight=False, soft_wrap=True,
        )


def progress_display(console: Console, *columns: Any, transient: bool = True) -> Any:
    """Rich's live ``Progress`` on a terminal; `PlainProgress` lines otherwise."""
    if not console.is_terminal:
        return PlainProgress(console)
    from rich.progress import Progress

    return Progress(*columns, console=console, transient=transient)


def as_flag(e: ProprioLogsError) -> str:
    """The error's message with the parameter it names (``e.param``) said as the running command's
    flag: ``window must be odd`` from ``train`` is ``--window must be odd``."""
    from typer._click.globals import get_current_context  # typer carries its own click

    text, ctx = str(e), get_current_context(silent=True)
    param = getattr(e, "param", None)
    flags = [o for p in (ctx.command.params if ctx else []) if p.name == param for o in p.opts if o.startswith("--")]
    if not param or not flags:
        return text
    return flags[0] + text[len(param):] if text.startswith(param + " ") else f"{flags[0]}: {text}"
