"""What a value read at the edge (a flag, a profile, a model's metadata) may be.

A value beyond these bounds is a typo or a damaged or hostile file, never a recording we could
fuse: it is refused where it is read, before anything is parsed or allocated, with an error that
names the value (cut short by `short_repr`, never the whole of it) and the bound. Torch-free,
numpy-free: the profile loader imports it.
"""

from __future__ import annotations

import math
import os
import re
import reprlib
import stat
from pathlib import Path

MIN_RATE_HZ = 0.001
"""Slowest grid, one row every 1000 s (the ``--rate`` flag's floor): a slower grid has no row to
speak of in any recording, and at 1e-300 Hz its period overflows the nanosecond clock."""

MAX_RATE_HZ = 1000.0
"""Fastest grid: the fastest proprioceptive streams we read (joint encoders, IMUs) are ~1 kHz, and
a grid faster than its fastest stream only interpolates more rows between the same two readings:
it invents data (and at 1e5 Hz a 20 s recording took 30 s and 4.2 GB)."""

MAX_GRID_ROWS = 10_000_000
"""Most rows of one fused grid (2.8 h at 1 kHz, 11.6 days at 10 Hz): batch fusion holds about
2.5 kB per row at 50 attributes (52 MB for the 20,000 rows of a 20 s recording at 1 kHz), so
this is already ~25 GB. Checked before the grid is allocated."""

MAX_WINDOW = 10_001
"""Longest model input, in grid steps (1000 s at 10 Hz; the shipped TCNs span 31, the method's
segments 70): odd, so that a centred TCN's window may equal it."""

MAX_WINDOW_VALUES = 1_000_000
"""Most values in one model input, window x attributes (shipped: 250 to 3,500): 4 MB of float32,
which opening a model runs once to check its graph. Training holds its windows in memory at
once, so no model trained on a real data set comes near."""

MAX_SECONDS = 1e6
"""Longest duration a profile gives (``trim_s``): 11.6 days, more than any recording; 1e300 s
overflows the nanosecond clock."""

MAX_GAP_FACTOR = 1e6
"""Largest ``max_gap_factor``: 1e6 median periods (2.8 h of a 100 Hz stream) already make no
bracket of a recording a gap; beyond, only infinity and overflow."""

MAX_ITEMS = 10_000
"""Most entries of one list in a profile or a model's metadata (names, lo, hi, paths, index,
classes, sensors, outputs, attributes): the shipped profiles have at most 65 attributes."""

MAX_NAME_CHARS = 256
"""Longest name (class, attribute, joint, field path, topic, profile): every message quotes them."""

MAX_NESTING = 32
"""Deepest nesting of a TOML or JSON text, in brackets, and most parts of one dotted TOML key
(shipped profiles nest 2, model metadata 4): the parsers recurse per bracket (RecursionError at
~1000) and tomllib's bookkeeping of a dotted key grows with the square of its parts (2.4 GB for
20,000)."""

MAX_TEXT_CHARS = 10_000_000
"""Largest model metadata property (shipped: under 50 kB; the training statistics grow with the
attributes), checked before parsing."""

MAX_PROFILE_CHARS = 1_000_000
"""Largest profile, file or text (shipped: under 3 kB; 10,000 attributes with their ranges are
~400 kB), checked before parsing: tomllib is pure Python and took 13 s on a 9.5 MB one."""

SHORT_REPR_CHARS = 40
"""About how much of a bad value an error quotes."""

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = SHORT_REPR_CHARS
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 4
_REPR.maxlevel = 2

SHIPPED_NAME = re.compile(r"[A-Za-z0-9_.-]+")
"""What a shipped profile's or model's name may be: a file name in its folder, never a path."""


def short_repr(value: object) -> str:
    """``repr(value)`` cut to about `SHORT_REPR_CHARS` (a long list or text says its length), cheap
    however large the value: an error quotes the value, not a 10 MB copy of it."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        return f"an integer of {value.bit_length():,} bits"
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: BLE001 (a value's own __repr__ may fail; the message must not)
        text = f"<{type(value).__name__}>"
    if (
        isinstance(value, (str, list, tuple, dict))
        and len(value) > 4
        and (len(text) > SHORT_REPR_CHARS or "..." in text)
    ):
        text += f" ({len(value):,} {'characters' if isinstance(value, str) else 'items'})"
    return text


def as_number(value: object) -> float | None:
    """A TOML or JSON number as a float (an integer too large for one as +-inf); None for anything
    else, booleans included."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def in_range(value: object, lo: float, hi: float, *, lo_open: bool = False) -> bool:
    """``value`` is a finite number within ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``): NaN never is."""
    x = as_number(value)
    return x is not None and math.isfinite(x) and (x > lo if lo_open else x >= lo) and x <= hi


_TOML_TOKENS = re.compile(
    r'''(?P<string>"""(?:[^"\\]++|\\[\s\S]?|"(?!""))*+(?:"""(?:"{0,2})|\Z)'''
    r"""|'''(?:[^']++|'(?!''))*+(?:'''(?:'{0,2})|\Z)"""
    r"""|"(?:[^"\\\n]++|\\[^\n]?)*+(?:"|(?=\n)|\Z)"""
    r"""|'[^'\n]*+(?:'|(?=\n)|\Z)"""
    r"|#[^\n]*+)"
    r"|(?P<open>[\[{])|(?P<close>[\]}])|(?P<dot>\.)|(?P<reset>[^\s\w\-+:])|(?P<newline>\n)"
)
_JSON_TOKENS = re.compile(r'(?P<string>"(?:[^"\\]++|\\[\s\S]?)*+(?:"|\Z))|(?P<open>[\[{])|(?P<close>[\]}])')


def text_problem(text: str, syntax: str, limit: int = MAX_TEXT_CHARS) -> str | None:
    """Why ``text`` (``syntax`` "toml" or "json") must not be parsed, or None: longer than
    ``limit`` characters, or nesting brackets, or (TOML) the parts of a dotted key, beyond
    `MAX_NESTING`. One linear scan that skips strings and comments (no backtracking), so it
    costs far less than the parse it guards."""
    if len(text) > limit:
        return f"is {len(text):,} characters long (at most {limit:,})"
    depth = deepest = dots = most_dots = 0
    for m in (_TOML_TOKENS if syntax == "toml" else _JSON_TOKENS).finditer(text):
        kind = m.lastgroup
        if kind == "open":
            depth += 1
            deepest = max(deepest, depth)
            dots = 0
        elif kind == "dot":
            dots += 1
            most_dots = max(most_dots, dots)
        elif kind != "string":
            if kind == "close":
                depth = max(0, depth - 1)
            dots = 0
    if deepest > MAX_NESTING:
        return f"nests brackets {deepest:,} deep (at most {MAX_NESTING})"
    if most_dots + 1 > MAX_NESTING:
        return f"has a dotted key of {most_dots + 1:,} parts (at most {MAX_NESTING})"
    return None


_SPECIAL = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def file_problem(path: Path) -> str | None:
    """What ``path`` is if it is no regular file (``"does not exist"``, ``"is a folder"``,
    ``"is a named pipe (FIFO)"``, ...), or None; found by ``stat``, never by opening it (opening a
    FIFO blocks until someone writes to it)."""
    try:
        mode = path.stat().st_mode
    except ValueError:
        return "is no valid path (it holds a NUL character)"
    except OSError as err:
        if path.is_symlink():
            return "is a symbolic link to a file that does not exist"
        return "does not exist" if not os.path.lexists(path) else f"cannot be read ({err.strerror})"
    if stat.S_ISREG(mode):
        return None
    return "is " + next((name for test, name in _SPECIAL if test(mode)), "no regular file")


def read_text(path: Path, limit: int) -> str:
    """A regular file's UTF-8 text, at most ``limit`` bytes: opened without blocking (a FIFO
    swapped in after `file_problem` fails rather than hangs) and sized before it is read.
    ``OSError`` or ``ValueError`` (too large, not UTF-8) otherwise, with the reason."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError("it is no regular file")
        if info.st_size > limit:
            raise ValueError(f"it is {info.st_size:,} bytes (at most {limit:,})")
        blob = f.read(limit + 1)
    if len(blob) > limit:
        raise ValueError(f"it is over {limit:,} bytes")
    return blob.decode("utf-8")
