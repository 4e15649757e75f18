"""What every command shares: consoles, one-line errors, interrupts and the quiet flag."""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console, ConsoleDimensions
from typer.exceptions import TyperException

from proprio_logs import errors
from proprio_logs.api import environment_errno, os_error_reason, os_error_text
from proprio_logs.cli._blame import as_flag, error_line, error_text
from proprio_logs.cli._extras import missing_extra
from proprio_logs.cli._text import one_line, plural, printable, safe_text
from proprio_logs.errors import ProprioLogsError

__all__ = [
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "PipeAwareConsole",
    "QuietOpt",
    "as_flag",
    "cli_errors",
    "err",
    "error",
    "exit_if_failed",
    "failure",
    "error_line",
    "error_text",
    "not_annotated",
    "note",
    "notes",
    "one_line",
    "out",
    "plural",
    "printable",
    "safe_text",
    "warn",
]

PIPE_WIDTH = 1000
"""Columns of a console writing to a pipe or file: wide enough that no table is cut with '…'."""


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


out = PipeAwareConsole(emoji=False)  # a ":cat:" in a topic or file name is shown as it is
err = PipeAwareConsole(stderr=True, emoji=False)
"""Errors and warnings: never silenced."""
notes = PipeAwareConsole(stderr=True, emoji=False)
"""Progress, ``wrote ...``, ``model: ...`` and other notes on stderr: silenced by ``-q``."""

EXIT_ERROR = 2
EXIT_INTERRUPTED = 130
"""128 + SIGINT, as a shell reports a command Ctrl-C stopped."""

F = TypeVar("F", bound=Callable[..., Any])


def _quiet(value: bool) -> bool:
    notes.quiet = bool(value)
    return value


QuietOpt = Annotated[
    bool,
    typer.Option(
        "--quiet",
        "-q",
        callback=_quiet,
        is_eager=True,
        help="No progress or notes on stderr; errors and warnings stay.",
    ),
]


def error(text: str) -> None:
    """``error: TEXT`` on stderr (``text`` is rich markup: escape what it quotes)."""
    err.print(f"[bold red]error:[/] {text}", highlight=False, soft_wrap=True)


def failure(e: BaseException, recording: Path | str) -> dict[str, str]:
    """One of several recordings failed: its error line on stderr now (the others go on), and
    the JSON object that stands for it, ``{"recording", "error"}``."""
    error(error_line(e, recording))
    return {"recording": str(recording), "error": error_text(e)}


def exit_if_failed(failed: int, total: int, others: str) -> None:
    """Exit 2 where any of ``total`` recordings failed; of several, a last line says how many and
    what became of the rest (``others``: "were written")."""
    if failed:
        if total > 1:
            error(f"{failed} of {plural(total, 'recording')} failed; the others {others}.")
        raise typer.Exit(EXIT_ERROR)


def note(text: str) -> None:
    """A note on stderr (plain text, printed as it is), unless ``-q``."""
    notes.print(printable(text), highlight=False, soft_wrap=True, markup=False)


def _fail(text: str, as_json: bool) -> None:
    """The command's one error: a line on stderr; with ``--json``, ``{"error": ...}`` on stdout too
    (so a failure never reads as an empty result)."""
    error(one_line(text))
    if as_json:
        typer.echo(json.dumps({"error": errors.one_line(text)}, indent=2))


def cli_errors(fn: F) -> F:
    """Turn a `ProprioLogsError` into one line on stderr and exit status 2 (never a traceback).

    So is the machine's refusal (permission, read-only or full disk, busy port:
    `proprio_logs._io.environment_errno`) and a missing optional extra (`_extras`), the user's to
    fix. Ctrl-C (and SIGTERM, `main` makes it one) ends with one line and exit status 130. Any
    other exception is a bug, but still reaches the user as one line (exit 2);
    ``PROPRIO_LOGS_DEBUG=1`` re-raises both for the traceback.
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        as_json = bool(kwargs.get("as_json"))
        try:
            return fn(*args, **kwargs)
        except ProprioLogsError as e:
            _fail(as_flag(e), as_json)
            raise typer.Exit(EXIT_ERROR) from None
        except (typer.Exit, typer.Abort, TyperException):  # exits and usage errors pass through
            raise
        except KeyboardInterrupt:
            err.print("interrupted: what was written so far is complete (outputs are written whole).", soft_wrap=True)
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except Exception as e:  # noqa: BLE001 (a bug must still not greet the user with a traceback)
            if os.environ.get("PROPRIO_LOGS_DEBUG"):
                raise
            code, extra = environment_errno(e), missing_extra(e)
            if extra is not None:
                _fail(extra, as_json)
            elif code is not None:
                _fail(
                    os_error_text(e) if isinstance(e, OSError) else f"{os_error_reason(code).capitalize()}: {e}",
                    as_json,
                )
            else:
                _fail(
                    f"unexpected {type(e).__name__}: {errors.one_line(e)}. This is a bug in proprio-logs; "
                    "rerun with PROPRIO_LOGS_DEBUG=1 for the traceback and report it.",
                    as_json,
                )
            raise typer.Exit(EXIT_ERROR) from None

    return wrapper  # type: ignore[return-value]


def not_annotated(other_s: dict[str, float], what: str) -> None:
    """One line for the time whose annotation is no class of the profile (not annotated)."""
    if other_s:
        k = 4
        names = ", ".join(f"{safe_text(repr(lab))} {sec:.1f} s" for lab, sec in list(other_s.items())[:k])
        more = f" and {len(other_s) - k} more" if len(other_s) > k else ""
        out.print(
            f"not annotated: {sum(other_s.values()):.1f} s whose annotation is no class of the profile "
            f"({names}{more}); {what}",
            highlight=False,
            soft_wrap=True,
        )


def warn(message: str) -> None:
    err.print(f"[yellow]warning:[/] {safe_text(message)}", highlight=False, soft_wrap=True)


def warn_for(recording: object, message: str) -> None:
    """A warning about one recording, named once: messages that start with its name keep theirs."""
    name = str(recording)
    warn(message if message.startswith(name) else f"{name}: {message}")
