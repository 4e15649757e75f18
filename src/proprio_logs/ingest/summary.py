"""What `proprio-logs info` reports about a recording, as one JSON-ready dict."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs.errors import ProprioLogsError
from proprio_logs.ingest.formats import open_source
from proprio_logs.ingest.message_fields import first_messages, imu_filled
from proprio_logs.ingest.recording import _time_source, inspect_clocks, read_labels
from proprio_logs.profiles.loader import load_profile, match_profile
from proprio_logs.profiles.model import ImuSensor, Profile
from proprio_logs.types import Annotations, TimeSource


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


MAX_LABELS = 50
"""Most distinct values of a text topic taken for activity labels without a profile saying which
topic holds them (``profile init`` takes no more classes either); more is free text."""


def _label_like(labels: Sequence[str]) -> bool:
    """Values that read as activity labels: at most `MAX_LABELS` of them, each held a while (one
    repeats, or there is a single message), not free text with a new value in every message."""
    distinct = len(set(labels))
    return 0 < distinct <= MAX_LABELS and (distinct < len(labels) or len(labels) == 1)


def summarize(
    path: Path | str, profile: Profile | str | None = None, *, time_source: TimeSource | str | None = None
) -> dict[str, Any]:
    """``{"path", "format", "duration_s", "time_source", "topics": [{"topic", "type", "encoding",
    "count", "rate_hz", "max_gap_s", "clock"}], "annotations": {label: seconds}, "profile",
    "warnings"}``.

    ``profile``: the profile to report (its missing topics become warnings); None: the
    matching shipped profile, if any. Annotations come from that profile's annotation topic.
    Rates and gaps are measured on ``time_source`` (default: the profile's, as fusion reads the
    recording, normally header stamps; with no profile, header stamps): each topic's ``clock``
    says which one its times are on (``header/log``: some messages have no header).
    """
    path = Path(path)
    topics = _topic_types_of(path)
    prof: Profile | None
    if isinstance(profile, Profile):
        prof = profile
    elif profile is not None:
        prof = load_profile(profile)
    else:
        name = match_profile(topics)
        prof = load_profile(name) if name else None
    ts = _time_source(time_source, prof)
    meta, clocks = inspect_clocks(path, time_source=ts)
    warnings = list(meta.warnings)
    topics = {t: i.type for t, i in meta.topics.items()}
    if prof is not None:
        for s in prof.sensors:
            if s.topic not in topics:
                warnings.append(f"Profile {prof.name!r} sensor {s.name!r} reads {s.topic}, which this recording lacks.")
    details = _details(path, meta)
    if prof is not None:
        warnings += _unfilled_imu_warnings(prof, details)
    annotations: dict[str, float] = {}
    ann_topic: str | None = None
    if prof is not None and prof.annotation is not None and prof.annotation.topic in topics:
        ann_topic = prof.annotation.topic
        try:
            ann = read_labels(path, ann_topic, field=prof.annotation.field, time_source=ts)
            annotations = label_durations(ann, meta.end_ns)
        except ProprioLogsError as err:
            warnings.append(f"Annotations on {ann_topic} could not be read: {err}")
    elif prof is None or prof.annotation is None:  # no profile to say which: a String topic of labels
        strings = sorted(t for t, ty in topics.items() if ty.split("/")[-1] == "String" and meta.topics[t].count)
        named = [t for t in strings if "command" in t or "activity" in t]
        for topic in [*named, *(t for t in strings if t not in named)]:
            try:
                ann = read_labels(path, topic, time_source=ts)
            except ProprioLogsError:
                continue
            if _label_like(ann.labels):  # not /chatter's or a log's text, a new value in every message
                ann_topic, annotations = topic, label_durations(ann, meta.end_ns)
                break
    return {
        "path": str(path),
        "format": meta.format,
        "duration_s": meta.duration_s,
        "time_source": ts.value,
        "topics": [
            {
                "topic": i.topic,
                "type": i.type,
                "encoding": i.encoding,
                "count": i.count,
                "rate_hz": i.rate_hz,
                "max_gap_s": i.max_gap_ns / 1e9 if i.max_gap_ns is not None else None,
                "clock": clocks.get(i.topic, "log"),
                **details.get(i.topic, {}),
            }
            for i in meta.topics.values()
        ],
        "annotations": annotations,
        "annotation_topic": ann_topic if annotations else None,
        "profile": prof.name if prof is not None else None,
        "warnings": warnings,
    }


def _topic_types_of(path: Path) -> dict[str, str]:
    src = open_source(path)
    try:
        return {c.topic: c.type for c in src.channels()}
    finally:
        src.close()


def _details(path: Path, meta: Any) -> dict[str, dict[str, Any]]:
    """Per JointState topic its ``joints`` (names of the first message), per Imu topic the
    ``imu_fields`` it fills (see `message_fields.imu_filled`); one message decoded per topic."""
    kinds = {t: i.type.split("/")[-1] for t, i in meta.topics.items() if i.count > 0}
    wanted = {t for t, k in kinds.items() if k in ("JointState", "Imu")}
    if not wanted:
        return {}
    try:
        first = first_messages(path, wanted)
    except ProprioLogsError:
        return {}
    out: dict[str, dict[str, Any]] = {}
    for t, msg in first.items():
        if kinds[t] == "JointState":
            out[t] = {"joints": [str(n) for n in msg.name]} if hasattr(msg, "name") else {}
        else:
            out[t] = {"imu_fields": list(imu_filled(msg))}
    return out


def _unfilled_imu_warnings(prof: Profile, details: dict[str, dict[str, Any]]) -> list[str]:
    out = []
    for s in prof.sensors:
        filled = details.get(s.topic, {}).get("imu_fields")
        if not isinstance(s, ImuSensor) or filled is None:
            continue
        for o in s.outputs:
            if o.field not in filled:
                out.append(
                    f"Profile {prof.name!r} IMU output {o.name!r} reads {o.field} of {s.topic}, which the recording does not "
                    f"fill ({o.field}_covariance[0] = -1 or all zeros): every grid row would be invalid; remove that output."
                )
    return out
