"""``label --segments``: a recording's annotated segments, each labelled as a whole by a segment model.

The per-step labeller answers "what is the body doing now"; a segment model answers "which motion
was this", and `learn.segment_label` says after how many readings it knew. This module is the
recording-level step: label a fused recording's segments and summarise them for the console, JSON
and the ``.segments`` table (`proprio_logs.api.label_segments_file` opens and fuses it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from proprio_logs.learn.segment_label import SegmentLabel, label_segments
from proprio_logs.learn.segments import SegmentModel
from proprio_logs.profiles import Profile
from proprio_logs.types import FusedFrame, Recording

SEGMENTS_SUFFIX = ".segments.parquet"
TABLE_COLUMNS = {
    "segment": "Int64",
    "start_s": "Float64",
    "end_s": "Float64",
    "start_ns": "Int64",
    "end_ns": "Int64",
    "annotated": "String",
    "predicted": "String",
    "correct": "Boolean",
    "confidence": "Float64",
    "readings": "Int64",
    "stable_from": "Int64",
    "stable_s": "Float64",
}
"""The ``.segments`` table's columns (`SegmentLabel.record`) and their polars types."""


@dataclass(frozen=True)
class SegmentReport:
    """What `segment_report` produced; times in ``records`` relative to ``t0_ns``."""

    recording: Path
    model_path: Path
    profile: Profile
    classes: tuple[str, ...]
    labels: list[SegmentLabel]
    t0_ns: int
    warnings: tuple[str, ...] = field(default=())

    def records(self) -> list[dict]:
        return [s.record(self.t0_ns) for s in self.labels]

    def table(self) -> pl.DataFrame:
        """The ``.segments`` table (polars), one row per segment, columns as `SegmentLabel.record`."""
        return pl.DataFrame(self.records(), schema={c: getattr(pl, t) for c, t in TABLE_COLUMNS.items()})

    def summary(self) -> dict:
        """Segments, how many are annotated with one of the model's classes (``scored``), the
        accuracy over those, and the median readings until the decision held."""
        scored = [s for s in self.labels if s.annotated in self.classes]
        stable = [s.stable_from for s in self.labels]
        return {
            "n_segments": len(self.labels),
            "scored": len(scored),
            "accuracy": float(np.mean([s.correct for s in scored])) if scored else None,
            "median_stable_from": float(np.median(stable)) if stable else None,
        }


def segment_report(recording: Recording, frame: FusedFrame, model: SegmentModel, model_path: Path) -> SegmentReport:
    """Each annotated segment of ``frame`` (the fused ``recording``, with ``model``'s profile)
    labelled by the segment model; a warning where the recording has no annotations."""
    prof = recording.meta.profile
    assert prof is not None  # the recording was read for the model's profile
    warnings: tuple[str, ...] = tuple(frame.warnings)
    if "commanded" not in frame.df.columns or frame.df["commanded"].null_count() == len(frame):
        where = (
            f"on {prof.annotation.topic}" if prof.annotation else f"(profile {prof.name!r} names no annotation topic)"
        )
        warnings += (f"{recording.meta.path.name} has no annotations {where}: no segments to label.",)
    t0 = recording.meta.origin_ns(frame.t_ns)
    labels = label_segments(model, frame)
    return SegmentReport(recording.meta.path, model_path, prof, tuple(model.metadata.classes), labels, t0, warnings)
