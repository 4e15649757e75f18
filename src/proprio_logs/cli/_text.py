"""Text from recordings and third parties made safe for the terminal, and one line long."""

from __future__ import annotations

import unicodedata

from rich.markup import escape

from proprio_logs import errors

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


def one_line(e: BaseException | str) -> str:
    """An error's text as the one line the CLI prints: whitespace runs (a third-party message's
    newlines) collapsed, rich markup in it escaped (a ``[/imu]`` in a message is no closing tag) and
    control characters shown as escapes (`safe_text`)."""
    return safe_text(errors.one_line(e))


def plural(n: int, word: str, many: str | None = None) -> str:
    """``1 recording``, ``2 recordings`` (``many``: the plural where it is not ``word + 's'``)."""
    return f"{n:,} {word if n == 1 else (many or word + 's')}"
