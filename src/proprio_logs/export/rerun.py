"""One Rerun recording of a robot recording: raw sensors, fused heatmap, activity lanes, deviations.

Everything goes column-wise (``send_columns``), never message by message. Two timelines:

* ``time``: duration since the recording's start, passed as int64 nanoseconds (exact; float
  seconds would be truncated by Rerun to the nanosecond below);
* ``timestamp``: the absolute reading time (nanoseconds since the Unix epoch for wall-clock
  recordings, since the simulator's zero for simulated ones).

Entities (the blueprint in `proprio_logs.export.blueprint` lays them out):

* ``/sensors/<sensor>`` (or ``/sensors/<sensor>/<part>`` for IMU parts such as
  ``angular_velocity``): raw `Stream` values as ``Scalars``, one series per field, named;
* ``/heatmap``: static ``Tensor`` float32[d, m] of the fused attributes (rows, profile order) ×
  grid steps, in ``[0, 1]``; ``/heatmap_rows``: the row names as a markdown document;
* ``/activity/commanded``, ``/activity/predicted``, ``/activity/deviation``: ``StateChange``
  lanes logged at changes only, styled by a static ``StateConfiguration``;
* ``/prediction/probability`` (one series per class) and ``/prediction/confidence``: ``Scalars``;
* ``/activity/training_fit``: where the model's inputs are unlike its training data
  (``Predictions.ood`` above 1), a ``StateChange`` lane; ``/prediction/ood``: that score as
  ``Scalars`` (only for models with training statistics);
* ``/events/deviations``: one ``TextLog`` (level ``WARN``) per deviation, at its start.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from proprio_logs.analyze.kinds import kind_of
from proprio_logs.errors import OutputError
from proprio_logs.types import UNKNOWN, Deviation, FusedFrame, Predictions, Recording, Stream


class ViewerError(OutputError):
    """The native viewer could not be started or fed (no display, no graphics driver)."""


APP_ID = "proprio-logs"
TIME = "time"
"""Duration timeline: nanoseconds since the recording's start."""
TIMESTAMP = "timestamp"
"""Timestamp timeline: the readings' own clock."""

SENSORS = "/sensors"
HEATMAP = "/heatmap"
HEATMAP_ROWS = "/heatmap_rows"
ACTIVITY = "/activity"
COMMANDED = "/activity/commanded"
PREDICTED = "/activity/predicted"
DEVIATION = "/activity/deviation"
PREDICTION = "/prediction"
PROBABILITY = "/prediction/probability"
CONFIDENCE = "/prediction/confidence"
EVENTS = "/events/deviations"
TRAINING_FIT = "/activity/training_fit"
OOD = "/prediction/ood"
UNLIKE_TRAINING = "unlike training data"
LIKE_TRAINING = "like training data"

HEATMAP_MAX_COLUMNS = 8192
"""Longest heatmap time axis (a GPU texture side); longer frames are averaged into bins."""

CLASS_COLORS: dict[str, int] = {
    "standing": 0x9E9E9EFF,
    "forward": 0x43A047FF,
    "backward": 0xE53935FF,
    "left": 0x1E88E5FF,
    "right": 0xFDD835FF,
    "rotate_cw": 0x8E24AAFF,
    "rotate_ccw": 0xFB8C00FF,
    UNKNOWN: 0x424242FF,
}
_PALETTE = (0x00ACC1FF, 0xD81B60FF, 0x7CB342FF, 0x5E35B1FF, 0xF4511EFF, 0x3949ABFF, 0xC0CA33FF, 0x6D4C41FF)
CONFIDENCE_COLOR = 0xFFFFFFFF


def class_color(label: str, classes: Sequence[str] = ()) -> int:
    """RGBA (0xRRGGBBAA) of an activity: fixed for the shipped classes, else from a palette."""
    if label in CLASS_COLORS:
        return CLASS_COLORS[label]
    others = [c for c in classes if c not in CLASS_COLORS]
    k = others.index(label) if label in others else sum(map(ord, label))
    return _PALETTE[k % len(_PALETTE)]


def _rgba(colors: Sequence[int]) -> np.ndarray:
    """0xRRGGBBAA ints as the uint32 array Rerun reads unambiguously."""
    return np.asarray(colors, dtype=np.uint32)


def time_origin(recording: Recording | None, frame: FusedFrame | None = None) -> int:
    """The viewer's time origin in ns, the one every report counts seconds from
    (`RecordingMeta.origin_ns`: the recording's start, else the first grid step); without a
    recording, the first grid step (0 without either)."""
    t = frame.t_ns if frame is not None else np.zeros(0, dtype=np.int64)
    if recording is None:
        return int(t[0]) if len(t) else 0
    return recording.meta.origin_ns(t)


def time_end(recording: Recording | None, frame: FusedFrame | None, t0: int) -> int:
    """Latest time of any reading or grid step, as ns since ``t0``."""
    ends: list[int] = []
    if recording is not None:
        if recording.meta.end_ns is not None:
            ends.append(int(recording.meta.end_ns))
        ends += [int(s.t_ns[-1]) for s in recording.streams.values() if len(s)]
    if frame is not None and len(frame):
        ends.append(int(frame.t_ns[-1]))
    return max(ends) - t0 if ends else 0


def time_columns(t_ns: np.ndarray, t0: int) -> list[rr.TimeColumn]:
    """Both timelines for int64 ns times: exact nanosecond durations since ``t0`` and timestamps."""
    t = np.asarray(t_ns, dtype=np.int64)
    return [
        rr.TimeColumn(TIME, duration=(t - np.int64(t0)).astype("timedelta64[ns]")),
        rr.TimeColumn(TIMESTAMP, timestamp=t.astype("datetime64[ns]")),
    ]


def sensor_entities(stream: Stream) -> list[tuple[str, list[int]]]:
    """``(entity path, field indices)`` per plot of a stream.

    Fields named ``part.component`` (IMU: ``angular_velocity.x`` ...) get one entity per part;
    anything else (joint names, field paths) one entity for the whole sensor.
    """
    base = f"{SENSORS}/{rr.escape_entity_path_part(stream.name)}"
    parts: dict[str, list[int]] = {}
    for i, f in enumerate(stream.fields):
        head, sep, _ = f.partition(".")
        parts.setdefault(head if sep else "", []).append(i)
    if len(parts) < 2 or "" in parts:
        return [(base, list(range(len(stream.fields))))]
    return [(f"{base}/{rr.escape_entity_path_part(p)}", idx) for p, idx in parts.items()]


def _series_name(stream: Stream, i: int, grouped: bool) -> str:
    f = stream.fields[i]
    return f.partition(".")[2] if grouped and "." in f else f


def log_sensors(rec: rr.RecordingStream, recording: Recording, t0: int) -> None:
    """Raw values of every stream on its own reading times, one ``Scalars`` entity per part."""
    for stream in recording.streams.values():
        if not len(stream):
            continue
        index = time_columns(stream.t_ns, t0)
        groups = sensor_entities(stream)
        for path, idx in groups:
            names = [_series_name(stream, i, len(groups) > 1) for i in idx]
            rec.log(path, rr.SeriesLines(names=names), static=True)
            values = np.ascontiguousarray(stream.values[:, idx], dtype=np.float64)
            rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values))


def heatmap_matrix(frame: FusedFrame, *, max_columns: int = HEATMAP_MAX_COLUMNS) -> tuple[np.ndarray, int, list[str]]:
    """The heatmap: float32[d, m] in ``[0, 1]``, the ns per column, and how each row was scaled.

    Rows are the frame's attributes in profile order. Rows whose values already lie in the unit
    range (the profile scaled them) pass unchanged; any other row (e.g. unscaled IMU values) is
    mapped by its 1st..99th percentile over the recording, clipped. Frames longer than
    ``max_columns`` steps are averaged into equal bins (NaN-aware: a bin with no value stays NaN).
    """
    x = frame.matrix()  # [n, d]
    n, d = x.shape
    how: list[str] = []
    out = np.empty_like(x)
    for j in range(d):
        col = x[:, j]
        fin = col[np.isfinite(col)]
        if fin.size == 0 or (fin.min() >= -1e-9 and fin.max() <= 1 + 1e-9):
            out[:, j] = col
            how.append("unit range (profile scaling)")
            continue
        lo, hi = np.percentile(fin, [1.0, 99.0])
        if hi <= lo:
            lo, hi = float(fin.min()), float(fin.max()) + 1e-12
        out[:, j] = np.clip((col - lo) / (hi - lo), 0.0, 1.0)
        how.append(f"{lo:.3g} .. {hi:.3g} mapped to 0 .. 1")
    step_ns = int(np.median(np.diff(frame.t_ns))) if n > 1 else 0
    k = max(1, -(-n // max_columns))
    if k > 1:
        m = -(-n // k)
        pad = np.full((m * k - n, d), np.nan)
        b = np.concatenate([out, pad]).reshape(m, k, d)
        fin = np.isfinite(b)
        cnt = fin.sum(axis=1)
        s = np.where(fin, b, 0.0).sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan)
        step_ns *= k
    return np.ascontiguousarray(out.T, dtype=np.float32), step_ns, how


def log_heatmap(rec: rr.RecordingStream, frame: FusedFrame) -> None:
    """The fused attributes × time as a static tensor, plus its row names as a document."""
    z, step_ns, how = heatmap_matrix(frame)
    step = f"time step ({step_ns / 1e9:g} s)" if step_ns else "time step"
    rec.log(HEATMAP, rr.Tensor(z, dim_names=["attribute", step], value_range=(0.0, 1.0)), static=True)
    lines = [
        f"**Heatmap rows** (top to bottom): {len(frame.attributes)} fused attributes of profile "
        f"`{frame.profile_name}`, {len(frame)} steps at {frame.rate_hz:g} Hz. Steps with no value (sensor "
        "gaps) take the lowest colour; the predicted lane marks them `unknown`.",
        "",
        "| row | attribute | shown as |",
        "| ---: | --- | --- |",
    ]
    lines += [f"| {i} | {a} | {h} |" for i, (a, h) in enumerate(zip(frame.attributes, how))]
    rec.log(HEATMAP_ROWS, rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN), static=True)


def _change_points(labels: Sequence[object]) -> np.ndarray:
    """Indices where a label differs from the one before (always including 0)."""
    lab = np.asarray(labels, dtype=object)
    if lab.size == 0:
        return np.zeros(0, dtype=np.int64)
    change = np.ones(lab.size, dtype=bool)
    change[1:] = lab[1:] != lab[:-1]
    return np.flatnonzero(change)


def _lane_config(rec: rr.RecordingStream, path: str, values: Sequence[str], classes: Sequence[str]) -> None:
    vals = list(dict.fromkeys(values))
    rec.log(
        path,
        rr.StateConfiguration(values=vals, labels=vals, colors=_rgba([class_color(v, classes) for v in vals])),
        static=True,
    )


def log_lane(
    rec: rr.RecordingStream, path: str, t_ns: np.ndarray, labels: Sequence[str | None], t0: int, classes: Sequence[str]
) -> int:
    """A step function as a state lane, logged at its changes only. ``None`` ends a segment.

    Returns the number of ``StateChange`` rows logged.
    """
    idx = _change_points(labels)
    if idx.size == 0:
        return 0
    states = ["" if labels[i] is None else str(labels[i]) for i in idx]
    _lane_config(rec, path, [s for s in (*classes, *states) if s], classes)
    rec.send_columns(
        path,
        indexes=time_columns(np.asarray(t_ns, dtype=np.int64)[idx], t0),
        columns=rr.StateChange.columns(state=states),
    )
    return int(idx.size)


def deviation_state(d: Deviation) -> str:
    """State value of a deviation on its lane: ``kind: observed``."""
    return f"{d.kind}: {d.observed}"


def deviation_text(d: Deviation, t0: int) -> str:
    """One sentence per deviation for the text log."""
    seq = " → ".join(d.observed_sequence) if len(d.observed_sequence) > 1 else d.observed
    a, b = (d.start_ns - t0) / 1e9, (d.end_ns - t0) / 1e9
    conf = f", confidence {d.confidence:.2f}" if np.isfinite(d.confidence) else ""
    return f"{d.kind}: commanded {d.commanded}, body did {seq}; {a:.2f}–{b:.2f} s ({d.duration_s:.2f} s{conf})"


def log_deviations(rec: rr.RecordingStream, deviations: Sequence[Deviation], t0: int) -> None:
    """Deviation segments as a lane (state at start, reset at end) and one text event each."""
    devs = sorted(deviations, key=lambda d: d.start_ns)
    if not devs:
        return
    states = [deviation_state(d) for d in devs]
    vals = list(dict.fromkeys(states))
    rec.log(
        DEVIATION,
        rr.StateConfiguration(values=vals, labels=vals, colors=_rgba([kind_of(v).rgba for v in vals])),
        static=True,
    )
    times: list[int] = []
    lane: list[str] = []
    starts = {d.start_ns for d in devs}
    for d, s in zip(devs, states):
        times.append(d.start_ns)
        lane.append(s)
        if d.end_ns not in starts:
            times.append(d.end_ns)
            lane.append("")
    order = np.argsort(np.asarray(times, dtype=np.int64), kind="stable")
    rec.send_columns(
        DEVIATION,
        indexes=time_columns(np.asarray(times, dtype=np.int64)[order], t0),
        columns=rr.StateChange.columns(state=[lane[i] for i in order]),
    )
    rec.send_columns(
        EVENTS,
        indexes=time_columns(np.array([d.start_ns for d in devs], dtype=np.int64), t0),
        columns=rr.TextLog.columns(text=[deviation_text(d, t0) for d in devs], level=["WARN"] * len(devs)),
    )


def log_predictions(rec: rr.RecordingStream, predictions: Predictions, t0: int) -> None:
    """Predicted lane, per-class probabilities and the confidence line (NaN on invalid steps)."""
    classes = predictions.classes
    log_lane(rec, PREDICTED, predictions.t_ns, list(predictions.predicted), t0, (*classes, UNKNOWN))
    index = time_columns(predictions.t_ns, t0)
    rec.log(
        PROBABILITY,
        rr.SeriesLines(names=list(classes), colors=_rgba([class_color(c, classes) for c in classes])),
        static=True,
    )
    rec.send_columns(
        PROBABILITY,
        indexes=index,
        columns=rr.Scalars.columns(scalars=np.ascontiguousarray(predictions.proba, dtype=np.float64)),
    )
    rec.log(
        CONFIDENCE, rr.SeriesLines(names=["confidence"], colors=_rgba([CONFIDENCE_COLOR]), widths=[2.5]), static=True
    )
    rec.send_columns(
        CONFIDENCE, indexes=index, columns=rr.Scalars.columns(scalars=predictions.confidence.astype(np.float64))
    )
    if predictions.ood is not None:
        log_training_fit(rec, predictions, t0)


def log_training_fit(rec: rr.RecordingStream, predictions: Predictions, t0: int) -> None:
    """The out-of-distribution lane and score (``Predictions.ood``: 1 is the model's threshold)."""
    score = np.asarray(predictions.ood, dtype=np.float64)
    state = [None if s != s else UNLIKE_TRAINING if s > 1.0 else LIKE_TRAINING for s in score]
    log_lane(rec, TRAINING_FIT, predictions.t_ns, state, t0, ())
    rec.log(OOD, rr.SeriesLines(names=["unlike training (1 = threshold)"], colors=_rgba([0xFF6D00FF])), static=True)
    rec.send_columns(OOD, indexes=time_columns(predictions.t_ns, t0), columns=rr.Scalars.columns(scalars=score))


def _commanded(recording: Recording | None, predictions: Predictions | None) -> tuple[np.ndarray, list[str | None]]:
    """The commanded step function: the recording's annotations, else the predictions' per-step copy."""
    if recording is not None and len(recording.annotations):
        return recording.annotations.t_ns, list(recording.annotations.labels)
    if predictions is not None and predictions.commanded is not None and any(predictions.commanded):
        return predictions.t_ns, list(predictions.commanded)
    return np.zeros(0, dtype=np.int64), []


def log_all(
    rec: rr.RecordingStream,
    recording: Recording | None,
    frame: FusedFrame | None,
    predictions: Predictions | None = None,
    deviations: Sequence[Deviation] = (),
) -> None:
    """Log everything of one recording into ``rec`` (call ``rec.save``/``spawn``/... first).

    Parts that are ``None`` (no model: no predictions; no annotations: no commanded lane) are left
    out, and `blueprint` leaves out their views.
    """
    t0 = time_origin(recording, frame)
    if recording is not None:
        rec.send_recording_name(Path(recording.meta.path).name)
        if t0 > 0:
            rec.send_recording_start_time_nanos(t0)
        log_sensors(rec, recording, t0)
    if frame is not None and len(frame):
        log_heatmap(rec, frame)
    classes: tuple[str, ...] = predictions.classes if predictions is not None else ()
    t_cmd, cmd = _commanded(recording, predictions)
    if cmd:
        log_lane(rec, COMMANDED, t_cmd, cmd, t0, classes)
    if predictions is not None and len(predictions):
        log_predictions(rec, predictions, t0)
    log_deviations(rec, deviations, t0)


def new_stream() -> rr.RecordingStream:
    """A fresh recording stream (its own random id, not the process-global one)."""
    return rr.RecordingStream(APP_ID, recording_id=uuid.uuid4())
