"""Help text that reads at 80 columns: tables of choices kept as written (click's ``\\b``).

The commands' help is click's plain layout (``rich_markup_mode=None`` on the app): an option's
flags and metavar on the left, its one-line help on the right, a flag shown as a flag
(``--json``, not ``--json <bool>``). Details live in each command's description, where lists
of choices (model kinds, scenarios) are such tables.
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable

WIDTH = 76
"""Characters of a help line: click indents the description by 2 within 80 columns."""


def table(title: str, rows: Iterable[tuple[str, str]]) -> str:
    """A ``\\b`` paragraph (click keeps its lines): ``title``, then ``name  description`` per
    row, descriptions wrapped in their own column and never broken at a hyphen."""
    rows = list(rows)
    left = max(len(n) for n, _ in rows) + 2
    lines = [title]
    for name, text in rows:
        wrapped = textwrap.wrap(text, WIDTH - left - 2, break_on_hyphens=False) or [""]
        lines.append(f"  {name.ljust(left)}{wrapped[0]}")
        lines += [" " * (left + 2) + w for w in wrapped[1:]]
    return "\b\n" + "\n".join(lines)


def words(title: str, values: Iterable[str]) -> str:
    """A ``\\b`` paragraph listing ``values`` after ``title``, wrapped between them (a value
    such as ``slick-interference`` is never split at its hyphen)."""
    text = ", ".join(values) + "."
    body = textwrap.wrap(text, WIDTH, initial_indent=title + " ", subsequent_indent="  ", break_on_hyphens=False)
    return "\b\n" + "\n".join(body)
