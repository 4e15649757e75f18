"""Typed, bounded keys of a profile's TOML tables, for the loader and every sensor kind's parser.

Every problem is a `ProfileError` naming the file, the key's full path and what was expected.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any

from proprio_logs.errors import ProfileError
from proprio_logs.limits import MAX_ITEMS, MAX_NAME_CHARS, as_number, in_range, short_repr


def _key(key: object) -> str:
    """A key as a message quotes it: cut short when a damaged file made it long."""
    text = str(key)
    return text if len(text) <= MAX_NAME_CHARS else f"{text[:40]}... ({len(text):,} characters)"


class Table:
    """Reads typed keys out of a TOML table, failing with the key's full path (``where``: the
    table's own, ``sensors[0].``); values are bounded (`proprio_logs.limits`: lists of at most
    MAX_ITEMS, names of at most MAX_NAME_CHARS)."""

    def __init__(self, table: Mapping[str, Any], where: str, source: str) -> None:
        if not isinstance(table, Mapping):
            raise ProfileError(f"Profile {source}: {where} must be a table, got {short_repr(table)}.")
        self.t, self.where, self.source = table, where, source

    def only(self, allowed: tuple[str, ...]) -> None:
        """`ProfileError` for a key not in ``allowed`` (a typo would otherwise load as the default)."""
        for key in self.t:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), allowed, n=1) if len(str(key)) <= MAX_NAME_CHARS else []
                hint = f"did you mean {close[0]!r}?" if close else f"expected one of {', '.join(allowed)}."
                raise ProfileError(
                    f"Profile {self.source}: unknown key '{self.where}{_key(key)}'; {hint} (docs/profiles.md lists every key)"
                )

    def fail(self, key: str, expected: str) -> ProfileError:
        got = self.t.get(key, "nothing")
        return ProfileError(
            f"Profile {self.source}: '{self.where}{_key(key)}' must be {expected}, got {short_repr(got)}."
        )

    def get(
        self, key: str, kind: type | tuple[type, ...], expected: str, default: Any = ..., *, long_ok: bool = False
    ) -> Any:
        """``self.t[key]`` of type ``kind`` (a list of at most MAX_ITEMS, a string of at most
        MAX_NAME_CHARS unless ``long_ok``), ``default`` when absent (`fail` without one)."""
        if key not in self.t:
            if default is ...:
                raise self.fail(key, expected)
            return default
        v = self.t[key]
        if (
            not isinstance(v, kind)
            or isinstance(v, bool)
            and bool not in (kind if isinstance(kind, tuple) else (kind,))
        ):
            raise self.fail(key, expected)
        if isinstance(v, list) and len(v) > MAX_ITEMS:
            raise self.fail(key, f"{expected}, at most {MAX_ITEMS:,} of them")
        if isinstance(v, str) and not long_ok and len(v) > MAX_NAME_CHARS:
            raise self.fail(key, f"{expected} of at most {MAX_NAME_CHARS} characters")
        return v

    def number(self, key: str, lo: float, hi: float, expected: str, default: float) -> float:
        """A finite number in ``[lo, hi]`` (``default`` when absent)."""
        v = self.get(key, (int, float), expected, default)
        if not in_range(v, lo, hi):
            raise self.fail(key, expected)
        return float(v)

    def str_list(self, key: str, default: Any = ...) -> tuple[str, ...] | None:
        v = self.get(key, list, "a list of strings", default)
        if v is None:
            return None
        if not all(isinstance(x, str) and x for x in v):
            raise self.fail(key, "a list of non-empty strings")
        if any(len(x) > MAX_NAME_CHARS for x in v):
            raise self.fail(key, f"a list of names of at most {MAX_NAME_CHARS} characters each")
        return tuple(v)

    def num_list(self, key: str, n: int, default: Any = ...) -> tuple[float, ...] | None:
        v = self.get(key, list, f"a list of {n} numbers", default)
        if v is None:
            return None
        if len(v) != n or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in v):
            raise self.fail(key, f"a list of {n} numbers (one per name)")
        bad = next((i for i, x in enumerate(v) if not math.isfinite(as_number(x) or 0.0)), None)
        if bad is not None:
            raise self.fail(key, f"a list of {n} finite numbers (not {short_repr(v[bad])} at index {bad})")
        return tuple(float(x) for x in v)

    def ranges(self, n: int, required: bool) -> tuple[tuple[float, ...] | None, tuple[float, ...] | None]:
        """``lo``/``hi``: ``n`` finite numbers each, given together, ``lo < hi`` entry by entry
        (both None when absent and not ``required``)."""
        lo = self.num_list("lo", n, ... if required else None)
        hi = self.num_list("hi", n, ... if required else None)
        if (lo is None) != (hi is None):
            raise self.fail("hi" if hi is None else "lo", "given together with 'lo'/'hi'")
        if lo is not None and hi is not None:
            bad = [i for i, (a, b) in enumerate(zip(lo, hi)) if not a < b]
            if bad:
                raise self.fail("hi", f"greater than 'lo' for every entry (not at index {bad[0]})")
        return lo, hi
