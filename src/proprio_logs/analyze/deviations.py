"""Deviation segments: where what the body did (predicted) disagrees with what the control commanded.

The method (thesis 5.3) reports a deviation when control and classifier disagree for a set time
(0.5 s). Transitions alone disagree for ~50-200 ms (the robot starts moving after the
annotation) and must not be reported, so:

* disagreement inside ``lag_s`` after an annotation change (the start lag, and the previous
  move still stopping) or before the next one (a move's deceleration ends just before the
  next annotation) does not count towards the minimum duration; a run that goes on past the
  guard still starts where the disagreement started, so an ignored command is reported from
  the command on;
* short agreement flickers (up to ``gap_s``) inside a disagreement are bridged;
* a segment never spans a change of the commanded activity (each has one ``commanded``).

All times are int64 nanoseconds; segments are half-open ``[start_ns, end_ns)`` on the grid.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
import polars as pl

from proprio_logs.analyze.kinds import DISAGREEMENT, IGNORED, INTERFERENCE, STALLED
from proprio_logs.fusion.labels import is_class
from proprio_logs.types import UNKNOWN, Deviation, Predictions

if TYPE_CHECKING:
    from proprio_logs.types import FusedFrame

DEFAULT_LAG_S = 0.5
"""Guard after an annotation change: the start lag (50-200 ms) plus the stop of the previous move."""
DEFAULT_GAP_S = 0.3
"""Longest agreement flicker bridged inside a disagreement."""


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` index pairs of the True runs of a boolean array."""
    m = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _step_ns(t_ns: np.ndarray) -> int:
    return int(np.median(np.diff(t_ns))) if len(t_ns) > 1 else 0


def command_spans(commanded: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` index pairs of constant commanded activity (``None`` runs excluded)."""
    n = len(commanded)
    if n == 0:
        return []
    change = np.ones(n, dtype=bool)
    change[1:] = commanded[1:] != commanded[:-1]
    starts = np.flatnonzero(change)
    stops = np.append(starts[1:], n)
    return [(int(a), int(b)) for a, b in zip(starts, stops) if commanded[a] is not None and commanded[a] != UNKNOWN]


def _collapse(labels: np.ndarray, min_run: int, drop: str) -> tuple[str, ...]:
    """Run-length sequence of labels without ``drop`` (the bridged commanded label), unknown and
    runs shorter than ``min_run`` steps."""
    runs: list[tuple[str, int]] = []
    for lab in labels:
        if runs and runs[-1][0] == lab:
            runs[-1] = (lab, runs[-1][1] + 1)
        else:
            runs.append((lab, 1))
    runs = [(lab, k) for lab, k in runs if lab not in (UNKNOWN, drop)]
    kept = [lab for lab, k in runs if k >= min_run] or [lab for lab, _ in runs]
    out: list[str] = []
    for lab in kept:
        if not out or out[-1] != lab:
            out.append(lab)
    return tuple(out)


def classify(
    commanded: str, observed: str, *, standing: str | None, moved_before: bool, motion: Collection[str] | None = None
) -> str:
    """The kind of a deviation.

    Between base-motion classes (``motion``; None: every class is) and with a rest class:
    ``interference``: the body moves while commanded to stand, or moves otherwise than commanded;
    ``ignored-command``: commanded motion, body standing from the command on;
    ``stalled``: commanded motion, the body moved as commanded and then stopped (a collision).
    Otherwise (no rest class, or a class the profile's twist does not call base motion):
    ``disagreement``, which says no more than that the body did other than commanded.
    """
    if standing is None or (
        motion is not None and not (commanded in motion and (observed in motion or observed == UNKNOWN))
    ):
        return DISAGREEMENT
    if commanded == standing or observed != standing:
        return INTERFERENCE
    return STALLED if moved_before else IGNORED


def find_deviations(
    pred: Predictions,
    *,
    min_duration_s: float = 0.5,
    standing: str | None = "standing",
    motion: Collection[str] | None = None,
    frame: FusedFrame | None = None,
    lag_s: float | None = None,
    gap_s: float = DEFAULT_GAP_S,
) -> list[Deviation]:
    """Maximal runs where the commanded and the predicted activity disagree for ``min_duration_s``.

    Args:
        pred: per-step predictions with ``commanded`` (without annotations there is nothing to
            compare: the result is empty; an annotation that is no class counts as none).
            Invalid steps (``unknown``) are neither agreement
            nor disagreement; they may be bridged like flickers.
        min_duration_s: shortest reported disagreement, not counting the ``lag_s`` guards.
        standing: the profile's standing class (None: it has none).
        motion: the classes that are base motion (`Profile.motion_classes`); deviation kinds
            name base motion only between them (see `classify`); None: every class is.
        frame: the fused frame the predictions came from; its measured ``lag_s`` widens the
            guard when longer than the default.
        lag_s: guard after and before an annotation change (default 0.5 s, or 2x the frame's measured lag
            if larger).
        gap_s: longest agreement flicker bridged inside a disagreement.

    Returns:
        Deviations in time order, ``end_ns`` exclusive (last step + one grid period).
    """
    n = len(pred)
    if pred.commanded is None or n == 0:
        return []
    if lag_s is None:
        lag_s = DEFAULT_LAG_S
        if frame is not None and frame.lag_s is not None:
            lag_s = min(max(lag_s, 2.0 * frame.lag_s), 1.0)
    t = np.asarray(pred.t_ns, dtype=np.int64)
    step = _step_ns(t)
    commanded = np.asarray(pred.commanded, dtype=object)
    commanded[~is_class(commanded, pred.classes)] = None  # an annotation that is no class: not annotated
    predicted = pred.predicted
    confidence = pred.confidence
    valid = np.asarray(pred.valid, dtype=bool)
    if pred.edge is not None:  # a padded window's label at the recording's edges is no evidence of a deviation
        valid = valid & ~np.asarray(pred.edge, dtype=bool)
    min_ns, lag_ns, gap_ns = int(min_duration_s * 1e9), int(lag_s * 1e9), int(gap_s * 1e9)

    out: list[Deviation] = []
    for a, b in command_spans(commanded):
        cmd = str(commanded[a])
        agree = valid[a:b] & (predicted[a:b] == cmd)
        disagree = valid[a:b] & ~agree
        runs = _runs(disagree)
        # bridge short non-disagreement gaps between disagreement runs of this span
        merged: list[list[int]] = []
        for s, e in runs:
            if merged and t[a + s] - t[a + merged[-1][1] - 1] - step <= gap_ns:
                merged[-1][1] = e
            else:
                merged.append([s, e])
        guard_end = int(t[a]) + lag_ns
        # the next annotation's guard; the recording's end is no annotation change
        guard_start = int(t[b - 1]) + step - lag_ns if b < n else int(t[b - 1]) + step
        for s, e in merged:
            i0, i1 = a + s, a + e  # [i0, i1) in the whole recording
            counted_start = max(int(t[i0]), guard_end)
            end = int(t[i1 - 1]) + step
            if min(end, guard_start) - counted_start < min_ns:
                continue
            seg_valid = valid[i0:i1] & (predicted[i0:i1] != cmd)
            labels = predicted[i0:i1][seg_valid]
            values, counts = np.unique(labels.astype(str), return_counts=True)
            observed = str(values[np.argmax(counts)]) if len(values) else UNKNOWN
            conf = float(np.nanmean(confidence[i0:i1][seg_valid])) if seg_valid.any() else float("nan")
            moved_before = bool(agree[:s].sum() * step >= min_ns) and cmd != standing
            kind = classify(cmd, observed, standing=standing, moved_before=moved_before, motion=motion)
            out.append(
                Deviation(
                    start_ns=int(t[i0]),
                    end_ns=end,
                    commanded=cmd,
                    observed=observed,
                    confidence=conf,
                    kind=kind,
                    observed_sequence=_collapse(predicted[i0:i1][valid[i0:i1]], min_run=2, drop=cmd),
                )
            )
    return out


def merge_deviations(primary: list[Deviation], secondary: list[Deviation]) -> list[Deviation]:
    """``primary`` plus the ``secondary`` deviations that overlap none of them, in time order.

    Used with the physical cross-check as primary: where physics (wheels, IMU) saw a deviation,
    its onset and span are measured, not learned; the classifier adds what physics cannot see.
    """
    kept = [d for d in secondary if not any(d.start_ns < p.end_ns and p.start_ns < d.end_ns for p in primary)]
    return sorted([*primary, *kept], key=lambda d: d.start_ns)


def deviation_mask(t_ns: np.ndarray, deviations: list[Deviation]) -> np.ndarray:
    """bool[n]: True on grid steps inside any deviation ``[start_ns, end_ns)``."""
    t = np.asarray(t_ns, dtype=np.int64)
    mask = np.zeros(len(t), dtype=bool)
    for d in deviations:
        mask |= (t >= d.start_ns) & (t < d.end_ns)
    return mask


def drop_deviations(frame: FusedFrame, deviations: list[Deviation]) -> FusedFrame:
    """The frame with rows inside deviations marked so training excludes them.

    Those rows get ``valid = False`` (windows and training use only valid rows) and
    ``commanded = None`` (their annotation is what the sensors contradict). Other columns are kept,
    so the grid stays equidistant.
    """
    mask = deviation_mask(frame.t_ns, deviations)
    if not mask.any():
        return frame
    m = pl.Series("_drop", mask)
    df = frame.df.with_columns(
        pl.when(m).then(False).otherwise(pl.col("valid")).alias("valid"),
        pl.when(m).then(None).otherwise(pl.col("commanded")).cast(pl.Utf8).alias("commanded"),
    )
    return replace(frame, df=df.select(frame.df.columns))
