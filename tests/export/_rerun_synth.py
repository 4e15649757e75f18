"""A small, fully known recording built from the types directly (no ingest/fusion/learn needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl

from proprio_logs.types import (
    Annotations,
    Deviation,
    FusedFrame,
    Predictions,
    Recording,
    RecordingMeta,
    Stream,
)

T0 = 1_765_000_000_123_456_789
"""An absolute start with odd nanoseconds: float seconds could not carry it exactly."""
CLASSES = ("standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw")
SCRIPT = [("standing", 4.0), ("forward", 6.0), ("left", 5.0), ("standing", 5.0)]
"""Commanded activity: (label, seconds); 20 s in all."""
DEVIATIONS_S = [(6.0, 8.5, "forward", "left", "interference"), (15.0, 16.2, "left", "standing", "stalled")]


def ns(seconds: float) -> int:
    return T0 + round(seconds * 1e9)


def _stream(name: str, topic: str, rate: float, fields: tuple[str, ...], duration: float, phase: float) -> Stream:
    n = int(duration * rate)
    t = T0 + 1_000 + (np.arange(n, dtype=np.int64) * round(1e9 / rate))
    k = np.arange(len(fields))
    values = np.sin(np.arange(n)[:, None] / (rate * 0.7) + k[None, :] + phase) * (1 + k[None, :])
    return Stream(name, topic, "synthetic", t, values.astype(np.float64), fields)


def make_recording(path: Path, *, annotations: bool = True, duration: float = 20.0) -> Recording:
    imu_fields = tuple(
        [f"angular_velocity.{c}" for c in "xyz"]
        + [f"linear_acceleration.{c}" for c in "xyz"]
        + [f"orientation.{c}" for c in "wxyz"]
    )
    streams = {
        "joint": _stream("joint", "/joint_states", 50.0, ("HeadYaw", "HeadPitch", "KneePitch"), duration, 0.0),
        "imu": _stream("imu", "/imu/base", 100.0, imu_fields, duration, 1.0),
        "current": _stream("current", "/joint_currents", 50.0, ("WheelFL", "WheelFR"), duration, 2.0),
    }
    if annotations:
        starts = np.cumsum([0.0] + [d for _, d in SCRIPT[:-1]])
        ann = Annotations(np.array([ns(s) for s in starts], dtype=np.int64), tuple(lab for lab, _ in SCRIPT), "/activity/commanded")
    else:
        ann = Annotations.empty()
    meta = RecordingMeta(path=path, format="mcap", start_ns=T0, end_ns=ns(duration))
    return Recording(streams, ann, meta)


ATTRIBUTES = ("j_HeadYaw", "j_HeadPitch", "j_KneePitch", "BaseAngularVelocityZ", "c_WheelFL", "c_WheelFR")


def grid(duration: float = 20.0, rate: float = 10.0) -> np.ndarray:
    return T0 + np.arange(int(duration * rate), dtype=np.int64) * round(1e9 / rate)


def commanded_on(t: np.ndarray) -> list[str]:
    out = []
    for ti in t:
        acc = 0.0
        lab = SCRIPT[0][0]
        for name, d in SCRIPT:
            if ti >= ns(acc):
                lab = name
            acc += d
        out.append(lab)
    return out


def make_frame(*, annotations: bool = True, duration: float = 20.0) -> FusedFrame:
    t = grid(duration)
    n = len(t)
    rng = np.random.default_rng(7)
    data: dict[str, object] = {"t_ns": t}
    for a in ATTRIBUTES:
        col = rng.random(n)
        if a == "BaseAngularVelocityZ":
            col = (col - 0.5) * 3.0  # not unit-scaled, like a raw IMU attribute
        data[a] = col
    x = np.column_stack([data[a] for a in ATTRIBUTES])
    x[30:35, 1] = np.nan  # a gap
    for j, a in enumerate(ATTRIBUTES):
        data[a] = x[:, j]
    valid = np.isfinite(x).all(axis=1)
    data["valid"] = valid
    data["commanded"] = commanded_on(t) if annotations else [None] * n
    data["near_transition"] = np.zeros(n, dtype=bool)
    df = pl.DataFrame(data, schema_overrides={"commanded": pl.Utf8})
    return FusedFrame(df, ATTRIBUTES, 10.0, "synthetic", "0" * 64, source="synthetic.mcap")


def make_predictions(frame: FusedFrame) -> Predictions:
    t = frame.t_ns
    n = len(t)
    truth = np.array(frame.df["commanded"].fill_null("standing").to_list(), dtype=object)
    for a, b, _, obs, _ in DEVIATIONS_S:
        truth[(t >= ns(a)) & (t < ns(b))] = obs
    proba = np.full((n, len(CLASSES)), 0.02, dtype=np.float32)
    for i, lab in enumerate(truth):
        proba[i, CLASSES.index(lab)] = 0.88
    valid = frame.valid.copy()
    proba[~valid] = np.nan
    cmd = frame.df["commanded"].to_list()
    return Predictions(
        t, CLASSES, proba, valid, commanded=None if all(c is None for c in cmd) else tuple(cmd), model="synthetic"
    )


def make_deviations() -> list[Deviation]:
    return [Deviation(ns(a), ns(b), c, o, 0.88, k, (o,)) for a, b, c, o, k in DEVIATIONS_S]


def read_rrd(path: Path) -> dict[str, dict[str, object]]:
    """Entity -> {"static": merged static row (dict), "temporal": pyarrow Table of its rows}.

    Read with Rerun's own ``.rrd`` reader (``rerun.chunk.RrdReader``), chunk by chunk.
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    static: dict[str, dict[str, object]] = {}
    batches: dict[str, list[pa.RecordBatch]] = {}
    for chunk in reader.stream().to_chunks():
        rb = chunk.to_record_batch()
        rb = rb.drop_columns(["rerun.controls.RowId"])
        if chunk.is_static:
            row = rb.to_pylist()[-1] if rb.num_rows else {}
            static.setdefault(chunk.entity_path, {}).update(row)
        else:
            batches.setdefault(chunk.entity_path, []).append(rb)
    out: dict[str, dict[str, object]] = {}
    for e in set(static) | set(batches):
        tab = None
        if e in batches:
            tab = pa.Table.from_batches(batches[e]).combine_chunks()
            if "time" in tab.column_names:
                tab = tab.sort_by("time")
        out[e] = {"static": static.get(e, {}), "temporal": tab}
    return out
