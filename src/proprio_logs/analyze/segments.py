"""``label --segments``: a recording's annotated segments, each labelled as a whole by a segment model.

The per-step labeller answers "what is the body doing now"; a segment model answers "which motion
was this", and `learn.segment_label` says after how many readings it knew. This module is the
recording-level front door: open and fuse the recording with the model's profile, label its
segments, and summarise them for the console, JSON and the ``.segments`` table.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from proprio_logs.learn.segment_label import SegmentLabel, label_segments
from proprio_logs.profiles import Profile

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
    """What `label_recording_segments` produced; times in ``records`` relative to ``t0_ns``."""

    recording: Path
    model_path: Path
    profile: Profile
    classes: tuple[str, ...]
    labels: list[SegmentLabel]
    t0_ns: int
    warnings: tuple[str, ...] = field(default=())

    def records(self) -> list[dict]:
        return [s.record(self.t0_ns) for s in self.labels]

    def table(self):
        """The ``.segments`` table (polars), one row per segment, columns as `SegmentLabel.record`."""
        import polars as pl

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


def label_recording_segments(
    path: Path | str,
    model: Path | str,
    *,
    profile: Profile | str | None = None,
    time_source: str | None = None,
    progress=None,
) -> SegmentReport:
    """Open the segment model and ``path`` (fused with the model's profile, or ``profile``) and
    label each annotated segment. `ModelError` if ``model`` is a per-step model or carries no
    profile and none is given."""
    from proprio_logs.errors import ModelError
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording
    from proprio_logs.learn.segments import open_segment_model
    from proprio_logs.profiles import load_profile

    try:
        sm = open_segment_model(model)
    except ModelError as e:
        raise ModelError(
            f"label --segments needs a segment model (train --kind lda-prefix or another segment kind): {e}",
            param="model",
        ) from e
    prof = profile or sm.profile
    if prof is None:
        raise ModelError(f"Model {sm.name} carries no profile; give the profile it was trained with.", param="profile")
    if not isinstance(prof, Profile):
        prof = load_profile(prof)
    rec = open_recording(path, prof, time_source=time_source, progress=progress)
    frame = fuse(rec, prof)
    warnings: tuple[str, ...] = tuple(frame.warnings)
    if "commanded" not in frame.df.columns or frame.df["commanded"].null_count() == len(frame):
        where = (
            f"on {prof.annotation.topic}" if prof.annotation else f"(profile {prof.name!r} names no annotation topic)"
        )
        warnings += (f"{Path(path).name} has no annotations {where}: no segments to label.",)
    t0 = int(rec.meta.start_ns or (frame.t_ns[0] if len(frame) else 0))
    return SegmentReport(
        Path(path), Path(model), prof, tuple(sm.metadata.classes), label_segments(sm, frame), t0, warnings
    )
