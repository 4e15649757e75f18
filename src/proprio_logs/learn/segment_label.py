"""Whole-segment labels (``label --segments``): each annotated segment's class by a segment model,
and from how many readings on that decision held.

A recogniser's answer after the whole segment is only half of what a user asks; the other half is
how early it could have given it. So each segment is classified from every prefix n = 1 ..
``readings`` (its valid readings, at most the model's window) and ``stable_from`` is the first n
from which the predicted class never changes again: the readings a robot must wait for the answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from proprio_logs.learn.segments import SegmentModel, segment_runs
from proprio_logs.types import FusedFrame


@dataclass(frozen=True)
class SegmentLabel:
    """One annotated segment, grid steps from ``start_ns`` to ``end_ns`` (half-open, int64 ns)."""

    index: int
    start_ns: int
    end_ns: int
    annotated: str
    predicted: str
    confidence: float
    """The model's probability of ``predicted`` after all ``readings``."""
    readings: int
    stable_from: int
    """The prefix length (readings) from which the predicted class stays ``predicted``."""
    rate_hz: float

    @property
    def correct(self) -> bool:
        return self.predicted == self.annotated

    @property
    def stable_s(self) -> float:
        """``stable_from`` in seconds after the segment's first reading."""
        return self.stable_from / self.rate_hz

    def record(self, t0_ns: int = 0) -> dict:
        """A flat JSON/table row; ``start_s``, ``end_s`` relative to ``t0_ns``."""
        return {
            "segment": self.index,
            "start_s": (self.start_ns - t0_ns) / 1e9,
            "end_s": (self.end_ns - t0_ns) / 1e9,
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
            "annotated": self.annotated,
            "predicted": self.predicted,
            "correct": self.correct,
            "confidence": self.confidence,
            "readings": self.readings,
            "stable_from": self.stable_from,
            "stable_s": self.stable_s,
        }


def stable_from(decisions: np.ndarray) -> int:
    """1-based length from which ``decisions`` (the class after 1, 2, ... readings) equals its last."""
    changed = np.flatnonzero(decisions != decisions[-1])
    return int(changed[-1]) + 2 if len(changed) else 1


def label_segments(
    model: SegmentModel, frame: FusedFrame, *, exclude: Sequence[str | None] | None = None
) -> list[SegmentLabel]:
    """Every annotated segment of ``frame`` (runs of ``commanded``, other than ``exclude``, default
    the model profile's standing class and unannotated steps) labelled by ``model``."""
    m = model.metadata
    if exclude is None:
        exclude = (getattr(model.profile, "standing_class", "standing") or "standing", None)
    runs, x = segment_runs(frame, m.attributes, max_len=m.window, exclude=exclude)
    if not runs:
        return []
    seqs = [x[r.start : r.stop] for r in runs]
    lens = np.array([len(s) for s in seqs])
    decisions = np.full((len(seqs), int(lens.max())), -1, np.int64)
    final = np.zeros((len(seqs), len(m.classes)), np.float32)
    for n in range(1, int(lens.max()) + 1):
        idx = np.flatnonzero(lens >= n)
        p = model.predict_prefix([seqs[i] for i in idx], n)
        decisions[idx, n - 1] = p.argmax(axis=1)
        last = idx[lens[idx] == n]
        final[last] = p[lens[idx] == n]
    t = frame.t_ns.astype(np.int64)
    step = int(round(1e9 / frame.rate_hz))
    out = []
    for i, (r, n) in enumerate(zip(runs, lens)):
        k = int(decisions[i, n - 1])
        out.append(
            SegmentLabel(
                i,
                int(t[r.start]),
                int(t[r.end - 1]) + step,
                r.label,
                m.classes[k],
                float(final[i, k]),
                int(n),
                stable_from(decisions[i, :n]),
                float(frame.rate_hz),
            )
        )
    return out
