"""The validation split of `train.train`: whole recordings, stratified by class, and time blocks.

A random draw of recordings can leave a class out of validation (five terrains, one run each
in a few runs: the early stop then watched four of them), or out of training. So recordings
go to validation so that every class held by two or more recordings has one in validation and
one in training; a class that only one recording holds (or, with fewer than three recordings,
every class) is validated on a time block of that recording: a contiguous stretch, the last
``holdout`` share of its steps unless the class would miss a part, in which case the block
starts at the class's own ``1 - holdout`` quantile. The block's rows are invalid in the training
copy, so no training window overlaps it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from proprio_logs.learn.data import labels
from proprio_logs.types import FusedFrame


@dataclass(frozen=True)
class Block:
    """Rows ``start .. end - 1`` of recording ``recording`` validate ``classes`` (seconds from its start)."""

    recording: str
    start: int
    end: int
    start_s: float
    end_s: float
    classes: tuple[str, ...]


@dataclass(frozen=True)
class Split:
    """Training and validation frames; ``val_recordings`` whole, ``blocks`` cut in time;
    ``missing``: classes trained on that no validation step has."""

    train: list[FusedFrame]
    val: list[FusedFrame]
    val_recordings: list[str] = field(default_factory=list)
    blocks: list[Block] = field(default_factory=list)
    missing: tuple[str, ...] = ()
    few: bool = False
    """Fewer than three recordings: every one gives a block (none can be spared whole)."""

    def describe(self) -> str:
        """One line for stderr: what validates, and why a block was cut."""
        parts = []
        if self.val_recordings:
            k = len(self.val_recordings)
            parts.append(f"{k} recording{'s' if k > 1 else ''} ({', '.join(self.val_recordings)})")
        for b in self.blocks:
            why = f" for {', '.join(b.classes)}" if b.classes and not self.few else ""
            parts.append(f"{b.recording} {b.start_s:.1f}-{b.end_s:.1f} s{why}")
        text = "held out for validation: " + ("; ".join(parts) if parts else "nothing")
        if self.few:
            text += " (time blocks: fewer than 3 recordings)"
        elif self.blocks:
            text += " (time blocks for classes too few recordings hold to spare one whole)"
        if self.missing:
            text += f"; no validation step of {', '.join(self.missing)}"
        return text


def class_counts(frames: Sequence[FusedFrame], classes: Sequence[str]) -> np.ndarray:
    """int64[recordings, classes]: valid, labelled steps of each class in each frame."""
    out = np.zeros((len(frames), len(classes)), np.int64)
    for r, f in enumerate(frames):
        y = labels(f, classes)[f.valid.astype(bool)]
        out[r] = np.bincount(y[y >= 0], minlength=len(classes))
    return out


def stratified_split(frames: Sequence[FusedFrame], classes: Sequence[str], *, holdout: float, seed: int = 0) -> Split:
    """Validation for ``holdout`` (a share in (0, 1)): ``round(holdout * n)`` whole recordings (at
    least one of three or more), more where a class needs one, drawn by ``seed``; time blocks for
    the rest (module docstring). Deterministic for a seed."""
    frames = list(frames)
    n = len(frames)
    counts = class_counts(frames, classes)
    holds = counts > 0
    order = np.random.default_rng(seed).permutation(n)
    in_val = np.zeros(n, bool)
    if n >= 3:

        def movable(r: int) -> bool:  # every class of r keeps a training recording
            train_holders = (holds & ~in_val[:, None]).sum(axis=0)
            return bool(np.all(train_holders[holds[r]] >= 2))

        for c in np.argsort(holds.sum(axis=0), kind="stable"):
            if holds[:, c].sum() >= 2 and not (holds[:, c] & in_val).any():
                for r in order:
                    if holds[r, c] and not in_val[r] and movable(int(r)):
                        in_val[r] = True
                        break
        want = min(max(int(round(holdout * n)), 1), n - 1)
        for r in order:
            if in_val.sum() >= want:
                break
            if not in_val[r] and movable(int(r)):
                in_val[r] = True
    # classes no whole validation recording has: validated on a block of a training recording
    need: dict[int, set[int]] = {}
    for c in range(len(classes)):
        if holds[:, c].any() and not (holds[:, c] & in_val).any():
            r = next(int(r) for r in order if holds[r, c] and not in_val[r])
            need.setdefault(r, set()).add(c)
    if n < 3:  # no recording can be spared whole: every one gives a block
        for r in range(n):
            need.setdefault(r, set())
    blocks: dict[int, Block] = {}
    for r, cs in need.items():
        y = labels(frames[r], classes)
        y = np.where(frames[r].valid.astype(bool), y, -1)
        blocks[r] = _block(frames[r], y, sorted(cs), classes, holdout)
    train, val = [], []
    for r, f in enumerate(frames):
        if in_val[r]:
            val.append(f)
        elif r in blocks:
            b = blocks[r]
            train.append(_without(f, b))
            val.append(dataclasses.replace(f, df=f.df.slice(b.start, b.end - b.start)))
        else:
            train.append(f)
    val_counts = class_counts(val, classes).sum(axis=0)
    train_counts = class_counts(train, classes).sum(axis=0)
    return Split(
        train=train,
        val=val,
        val_recordings=[_name(frames[r]) for r in range(n) if in_val[r]],
        blocks=[blocks[r] for r in sorted(blocks)],
        missing=tuple(c for i, c in enumerate(classes) if train_counts[i] and not val_counts[i]),
        few=n < 3,
    )


def _block(frame: FusedFrame, y: np.ndarray, need: list[int], classes: Sequence[str], share: float) -> Block:
    """``share`` of the rows: the last ones, or from the ``1 - share`` quantile of a class in
    ``need`` on, whichever leaves the most of those classes in both parts (ties: the latest)."""
    n = len(frame)
    size = max(1, math.ceil(share * n))
    rows = [np.flatnonzero(y == c) for c in need]
    starts = {n - size} | {int(r[min(len(r) - 1, int((1 - share) * len(r)))]) for r in rows}

    def both(start: int) -> int:
        inside = [int(((r >= start) & (r < start + size)).sum()) for r in rows]
        return sum(0 < k < len(r) for k, r in zip(inside, rows))

    start = max(sorted(starts), key=lambda s: (both(s), s))
    end = min(n, start + size)
    t = frame.t_ns
    return Block(
        recording=_name(frame),
        start=start,
        end=end,
        start_s=float(t[start] - t[0]) / 1e9,
        end_s=float(t[end - 1] - t[0]) / 1e9 + 1.0 / frame.rate_hz,
        classes=tuple(classes[c] for c in need),
    )


def _without(frame: FusedFrame, b: Block) -> FusedFrame:
    """``frame`` with the block's rows invalid: no training window reads them."""
    keep = np.ones(len(frame), bool)
    keep[b.start : b.end] = False
    df = frame.df.with_columns(pl.Series("valid", frame.valid.astype(bool) & keep))
    return dataclasses.replace(frame, df=df)


def _name(frame: FusedFrame) -> str:
    return Path(frame.source).name if frame.source else ""
