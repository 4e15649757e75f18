"""What every command shares: consoles, one-line errors and their flags, exit codes."""

from __future__ import annotations

import functools
import os
import unicodedata
from collections.abc import Callable
from typing import Any, TypeVar

import typer
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from typer.exceptions import TyperException

from proprio_logs._io import environment_errno, os_error_reason, os_error_text
from proprio_logs.errors import ProprioLogsError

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

EXIT_ERROR = 2

F = TypeVar("F", bound=Callable[..., Any])


def one_line(e: BaseException | str) -> str:
    """An error's text as the one line the CLI prints: whitespace runs (a third-party message's
    newlines) collapsed, rich markup in it escaped (a ``[/imu]`` in a message is no closing tag) and
    control characters shown as escapes (`safe_text`)."""
    return safe_text(" ".join(str(e).split()))


def cli_errors(fn: F) -> F:
    """Turn a `ProprioLogsError` into one line on stderr and exit status 2 (never a traceback).

    So is the machine's refusal (permission, read-only or full disk, busy port:
    `proprio_logs._io.environment_errno`), the user's to fix. Any other exception is a bug, but
    still reaches the user as one line (exit 2); ``PROPRIO_LOGS_DEBUG=1`` re-raises both for the
    traceback.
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
            code = environment_errno(e)
            if code is not None:
                text = os_error_text(e) if isinstance(e, OSError) else f"{os_error_reason(code).capitalize()}: {e}"
                err.print(f"[bold red]error:[/] {one_line(text)}", highlight=False, soft_wrap=True)
                raise typer.Exit(EXIT_ERROR) from None
            err.print(
                f"[bold red]error:[/] unexpected {type(e).__name__}: {one_line(e)}. This is a bug in proprio-logs; "
                "rerun with PROPRIO_LOGS_DEBUG=1 for the traceback and report it.",
                highlight=False,
                soft_wrap=True,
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


def as_flag(e: ProprioLogsError) -> str:
    """The error's message with the parameter it names (``e.param``) said as the running command's
    flag: ``window must be odd`` from ``train`` is ``--window must be odd``. A parameter is the
    command's of that name or with that flag (``time_source``: ``--time-source``); an argument is
    said as in the usage line (``MODEL``). A message that does not start with its name gets the
    flag in front; a command without the parameter gives the message as is."""
    from typer._click.globals import get_current_context  # typer carries its own click

    text, ctx, param = str(e), get_current_context(silent=True), e.param
    if not param or ctx is None:
        return text
    flag = "--" + param.replace("_", "-")
    names = [
        str(p.name).upper()
        if p.param_type_name == "argument"
        else next((o for o in p.opts if o.startswith("--")), p.opts[0])
        for p in ctx.command.params
        if p.name == param or flag in p.opts
    ]
    if not names:
        return text
    return names[0] + text[len(param) :] if text.startswith((param + " ", param + ":")) else f"{names[0]}: {text}"


def error_text(e: BaseException) -> str:
    """A failed recording's message as the CLI says it, plain (the ``"error"`` of a ``--json``
    document): whitespace runs collapsed, the parameter at fault of a `ProprioLogsError` said as
    its flag (`as_flag`)."""
    return " ".join((as_flag(e) if isinstance(e, ProprioLogsError) else str(e)).split())


def error_line(e: BaseException) -> str:
    """What the CLI prints after ``error:`` for a recording that failed: `error_text` made safe for
    the terminal (`safe_text`)."""
    return safe_text(error_text(e))


_BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
"""Bidirectional controls: they reorder what a terminal shows after them (Trojan Source)."""


def printable(s: object) -> str:
    """``s`` with every control character a recording's name could smuggle to the terminal (C0,
    DEL, C1: ESC starts its colour, title and cursor sequences), bidirectional controls and line
    separators shown as a visible escape (``\\x1b``, ``\\u202e``); everything else as it is."""
    text = str(s)
    if text.isprintable() and not _BIDI.intersection(text):
        return text
    return "".join(_visible(ch) for ch in text)


def _visible(ch: str) -> str:
    if ch in _BIDI or unicodedata.category(ch) in ("Cc", "Zl", "Zp"):
        return f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}"
    return ch


def safe_text(s: object) -> str:
    """``s`` (a name from a recording, a file name, a message quoting them) to put in a rich
    markup string: its markup escaped (``[bold]`` shows as typed) and its control characters
    visible (`printable`). Table cells take ``rich.text.Text(printable(s))``; JSON keeps the
    exact names."""
    return escape(printable(s))
