"""Per-step labels from annotation events: the commanded activity and transition marks."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

import numpy as np
import polars as pl

from proprio_logs.types import Annotations, FusedFrame


def labels_on_grid(annotations: Annotations, t_ns: np.ndarray) -> np.ndarray:
    """object[n]: the annotation in force at each ``t_ns`` (step function), None before the first.

    An annotation at exactly ``t_i`` already holds at ``t_i``.
    """
    out = np.full(len(t_ns), None, dtype=object)
    if len(annotations) == 0 or len(t_ns) == 0:
        return out
    k = np.searchsorted(np.asarray(annotations.t_ns, dtype=np.int64), t_ns, side="right") - 1
    has = k >= 0
    out[has] = np.asarray(annotations.labels, dtype=object)[k[has]]
    return out


def change_times(annotations: Annotations) -> np.ndarray:
    """int64[m]: annotation times where the label differs from the one before (the first counts)."""
    if len(annotations) == 0:
        return np.zeros(0, dtype=np.int64)
    labels = np.asarray(annotations.labels, dtype=object)
    keep = np.ones(len(labels), dtype=bool)
    keep[1:] = labels[1:] != labels[:-1]
    return np.asarray(annotations.t_ns, dtype=np.int64)[keep]


def near_transition(annotations: Annotations, t_ns: np.ndarray, trim_s: float) -> np.ndarray:
    """bool[n]: steps within ``trim_s`` (inclusive) of a label change, to exclude from training."""
    changes = change_times(annotations)
    out = np.zeros(len(t_ns), dtype=bool)
    if len(changes) == 0 or len(t_ns) == 0:
        return out
    trim = int(round(trim_s * 1e9))
    k = np.searchsorted(changes, t_ns)
    after = np.abs(changes[np.minimum(k, len(changes) - 1)] - t_ns)
    before = np.abs(t_ns - changes[np.maximum(k - 1, 0)])
    return np.minimum(after, before) <= trim


def retrim(frame: FusedFrame, trim_s: float) -> FusedFrame:
    """A stored frame with ``near_transition`` recomputed for another trim, from its label changes."""
    cmd = np.asarray(frame.df["commanded"].to_list(), dtype=object)
    keep = np.ones(len(cmd), dtype=bool)
    keep[1:] = cmd[1:] != cmd[:-1]
    keep &= cmd != None  # noqa: E711 (element-wise)
    ann = Annotations(frame.t_ns[keep].astype(np.int64), tuple(cmd[keep]))
    near = near_transition(ann, frame.t_ns, trim_s)
    return dataclasses.replace(frame, df=frame.df.with_columns(pl.Series("near_transition", near)))


def is_class(commanded: Sequence[str | None] | np.ndarray, classes: Iterable[str]) -> np.ndarray:
    """bool[n]: the step's annotation is one of ``classes``.

    The one rule for every stage: an annotation that is no class (a label the profile does not
    list, or none) means "not annotated": not trained on, not scored, never a deviation.
    """
    allowed = set(classes)
    return np.fromiter((c in allowed for c in commanded), dtype=bool, count=len(commanded))


def other_annotations(
    commanded: Iterable[str | None] | np.ndarray, classes: Iterable[str], step_s: float
) -> dict[str, float]:
    """Seconds per annotation that is no class of ``classes`` (what `is_class` leaves out)."""
    allowed = set(classes)
    steps: dict[str, int] = {}
    for c in commanded:
        if c is not None and c not in allowed:
            steps[c] = steps.get(c, 0) + 1
    return {c: k * step_s for c, k in sorted(steps.items(), key=lambda kv: -kv[1])}
