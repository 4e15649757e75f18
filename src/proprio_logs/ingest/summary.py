"""What `proprio-logs info` reports about a recording, as one JSON-ready dict."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs.errors import ProprioLogsError
from proprio_logs.ingest.recording import inspect, read_labels
from proprio_logs.profiles.loader import load_profile, match_profile
from proprio_logs.profiles.model import Profile
from proprio_logs.types import Annotations


def label_durations(ann: Annotations, end_ns: int | None) -> dict[str, float]:
    """Total seconds each label holds (the last one until ``end_ns``), in first-seen order."""
    if len(ann) == 0:
        return {}
    t = ann.t_ns.astype(np.int64)
    stop = np.append(t[1:], max(int(end_ns if end_ns is not None else t[-1]), int(t[-1])))
    out: dict[str, float] = {}
    for label, d in zip(ann.labels, (stop - t) / 1e9):
        out[label] = out.get(label, 0.0) + float(d)
    return out


def summarize(path: Path | str, profile: Profile | str | None = None) -> dict[str, Any]:
    """``{"path", "format", "duration_s", "topics": [{"topic", "type", "encoding", "count",
    "rate_hz", "max_gap_s"}], "annotations": {label: seconds}, "profile", "warnings"}``.

    ``profile``: the profile to report (its missing topics become warnings); None: the
    matching shipped profile, if any. Annotations come from that profile's annotation topic.
    """
    path = Path(path)
    meta = inspect(path)
    warnings = list(meta.warnings)
    topics = {t: i.type for t, i in meta.topics.items()}
    prof: Profile | None
    if isinstance(profile, Profile):
        prof = profile
    elif profile is not None:
        prof = load_profile(profile)
    else:
        name = match_profile(topics)
        prof = load_profile(name) if name else None
    if prof is not None:
        for s in prof.sensors:
            if s.topic not in topics:
                warnings.append(f"Profile {prof.name!r} sensor {s.name!r} reads {s.topic}, which this recording lacks.")
    annotations: dict[str, float] = {}
    if prof is not None and prof.annotation is not None and prof.annotation.topic in topics:
        try:
            ann = read_labels(path, prof.annotation.topic, field=prof.annotation.field)
            annotations = label_durations(ann, meta.end_ns)
        except ProprioLogsError as err:
            warnings.append(f"Annotations on {prof.annotation.topic} could not be read: {err}")
    return {
        "path": str(path),
        "format": meta.format,
        "duration_s": meta.duration_s,
        "topics": [
            {
                "topic": i.topic, "type": i.type, "encoding": i.encoding, "count": i.count,
                "rate_hz": i.rate_hz, "max_gap_s": i.max_gap_ns / 1e9 if i.max_gap_ns is not None else None,
            }
            for i in meta.topics.values()
        ],
        "annotations": annotations,
        "profile": prof.name if prof is not None else None,
        "warnings": warnings,
    }
