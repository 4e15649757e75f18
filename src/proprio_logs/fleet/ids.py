"""Stable, unique recording ids: the path relative to the inputs' common root, made safe as a
Hive partition value and a file name (``robot1/day 2/run.mcap`` -> ``robot1__day_2__run.mcap``)."""

from __future__ import annotations

import hashlib
import os
import re
from collections.abc import Sequence
from pathlib import Path

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def common_root(paths: Sequence[Path]) -> Path:
    """The deepest folder holding every recording (resolved), e.g. the fleet's data folder."""
    parents = [os.path.dirname(os.path.abspath(p)) for p in paths]
    return Path(os.path.commonpath(parents)) if parents else Path.cwd()


def safe_id(relative: str) -> str:
    """``a/b c/d.mcap`` -> ``a__b_c__d.mcap``: only letters, digits, ``._-`` and ``__`` between folders."""
    parts = [_UNSAFE.sub("_", p).strip("_") or "_" for p in Path(relative).parts]
    out = "__".join(parts)
    return out if out.strip(".") else "_" + out


def recording_ids(paths: Sequence[Path]) -> list[str]:
    """One id per path, in order: `safe_id` of the path relative to `common_root`; where two
    would collide after making them safe, each colliding id gets 8 hex of its path's sha256."""
    root = common_root(paths)
    rel = [os.path.relpath(os.path.abspath(p), root) for p in paths]
    ids = [safe_id(r) for r in rel]
    counts: dict[str, int] = {}
    for i in ids:
        counts[i] = counts.get(i, 0) + 1
    return [f"{i}-{hashlib.sha256(r.encode()).hexdigest()[:8]}" if counts[i] > 1 else i for i, r in zip(ids, rel)]
