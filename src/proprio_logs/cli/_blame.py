"""Which thing an error blames, said once: the flag the user gave, or else the file.

A library error names the parameter at fault (`ProprioLogsError.param`); the CLI says it as the
running command's flag when the user gave that flag, or it has a default the user can change.
A parameter the user left out and that has no value of its own was derived from something else
(the profile from ``--model`` or from the recording's topics), so that is blamed instead.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from typer._click.core import ParameterSource
from typer._click.globals import get_current_context

from proprio_logs.cli._text import safe_text
from proprio_logs.errors import ProprioLogsError, one_line

DERIVED_FROM = {"profile": "model"}
"""A parameter left out is taken from another one given: the profile from the model's metadata."""
ADVICE = {
    "model": ("Pick the right --profile or fix the sensor's topic.", "Pick a model made for this recording's robot.")
}
"""Advice a library message gives for its own parameter, said for the flag blamed instead."""


def _context() -> Any:
    return get_current_context(silent=True)


def _param(ctx: Any, param: str) -> Any:
    """The running command's parameter called ``param`` or with its flag (``time_source``:
    ``--time-source``); None where it has none."""
    flag = "--" + param.replace("_", "-")
    return next((p for p in ctx.command.params if p.name == param or flag in p.opts), None)


def _name(ctx: Any, param: str) -> str | None:
    """``param`` said as the running command's flag or, an argument, as in the usage line
    (``MODEL``); None where the command has no such parameter."""
    p = _param(ctx, param)
    if p is None:
        return None
    if p.param_type_name == "argument":
        return str(p.metavar or p.name).upper()
    return next((o for o in p.opts if o.startswith("--")), p.opts[0])


def left_out(ctx: Any, param: str) -> bool:
    """The user gave no value for ``param`` and it has none of its own (None)."""
    p = _param(ctx, param)
    if p is None:
        return True
    return ctx.params.get(p.name) is None and ctx.get_parameter_source(p.name) in (None, ParameterSource.DEFAULT)


def _named_first(e: ProprioLogsError) -> bool:
    """The message starts with its parameter's name (``window must be odd``): it is that one's."""
    return bool(e.param) and str(e).startswith((f"{e.param} ", f"{e.param}:"))


def blamed_flag(e: ProprioLogsError) -> str | None:
    """The flag ``e`` is the fault of (`module doc`), or None: the recording's, or no flag's."""
    ctx, param = _context(), e.param
    if not param or ctx is None or _name(ctx, param) is None:
        return None
    if left_out(ctx, param) and not _named_first(e):
        other = DERIVED_FROM.get(param)
        return _name(ctx, other) if other and not left_out(ctx, other) else None
    return _name(ctx, param)


def as_flag(e: ProprioLogsError) -> str:
    """The error's message with the flag at fault (`blamed_flag`) first: ``window must be odd``
    from ``train`` is ``--window must be odd``; a message that does not start with the
    parameter's name gets ``--flag: `` in front; with no flag at fault, the message as is."""
    text, flag = str(e), blamed_flag(e)
    if flag is None:
        return text
    param = str(e.param)
    if flag != _name(_context(), param) and flag.lstrip("-") in ADVICE:
        text = text.replace(*ADVICE[flag.lstrip("-")])
    if _named_first(e) and flag == _name(_context(), param):
        return flag + text[len(param) :]
    return f"{flag}: {text}"


def error_text(e: BaseException, rec: Path | str | None = None) -> str:
    """A failed recording's message as the CLI says it, plain (the ``"error"`` of a ``--json``
    document): whitespace runs collapsed, the flag at fault first (`as_flag`); with ``rec``, the
    recording in front where the message neither blames a flag nor names the recording."""
    text = one_line(as_flag(e) if isinstance(e, ProprioLogsError) else e)
    if rec is None or (isinstance(e, ProprioLogsError) and blamed_flag(e)) or str(rec) in text:
        return text
    return f"{rec}: {text}"


def error_line(e: BaseException, rec: Path | str | None = None) -> str:
    """What the CLI prints after ``error:`` for a recording that failed: `error_text` made safe
    for the terminal (`safe_text`)."""
    return safe_text(error_text(e, rec))
