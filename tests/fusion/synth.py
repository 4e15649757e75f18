"""Synthetic recordings built directly from `proprio_logs.types` (known signals, exact times)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from proprio_logs.profiles.model import ImuSensor, Profile
from proprio_logs.types import Annotations, Recording, RecordingMeta, Stream

START_NS = 1_700_000_000_123_456_789


def times(rate_hz: float, duration_s: float, *, start_ns: int = START_NS, jitter: float = 0.0,
          rng: np.random.Generator | None = None, gaps: Sequence[tuple[float, float]] = ()) -> np.ndarray:
    """int64 reading times at ``rate_hz`` with uniform jitter (fraction of a period), minus
    ``gaps`` given as (start_s, end_s) relative to ``start_ns``."""
    period = 1e9 / rate_hz
    n = int(duration_s * rate_hz) + 1
    t = np.arange(n) * period
    if jitter:
        assert rng is not None
        t = t + rng.uniform(-jitter, jitter, n) * period
    t = start_ns + np.round(t).astype(np.int64)
    t = np.unique(t)
    rel = (t - start_ns) / 1e9
    for a, b in gaps:
        t = t[~((rel > a) & (rel < b))]
        rel = (t - start_ns) / 1e9
    return t


def yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2)], axis=1)


def pepper_like(
    profile: Profile,
    duration_s: float = 20.0,
    *,
    seed: int = 0,
    jitter: float = 0.0,
    rates: Mapping[str, float] | None = None,
    gaps: Mapping[str, Sequence[tuple[float, float]]] | None = None,
    signal: Callable[[np.ndarray, int], np.ndarray] | None = None,
    annotations: Annotations | None = None,
    flip_quaternions: bool = True,
) -> Recording:
    """A recording with one stream per profile sensor.

    Joint/fields sensors: ``signal(t_s, d)`` (default smooth sines inside the ranges). IMU:
    rotating base (yaw ramp), gravity plus a small motion, quaternions randomly negated.
    """
    rng = np.random.default_rng(seed)
    rates = dict(rates or {})
    gaps = gaps or {}
    streams: dict[str, Stream] = {}
    for s in profile.sensors:
        rate = rates.get(s.name, 50.0 if s.name == "joint" else 10.0)
        t = times(rate, duration_s, jitter=jitter, rng=rng, gaps=gaps.get(s.name, ()))
        ts = (t - START_NS) / 1e9
        fields = s.raw_fields
        if isinstance(s, ImuSensor):
            cols = {}
            w = 0.4 * np.sin(0.5 * ts)
            cols.update({"angular_velocity.x": 0.01 * np.sin(3 * ts), "angular_velocity.y": 0.02 * np.cos(2 * ts),
                         "angular_velocity.z": w})
            cols.update({"linear_acceleration.x": 0.3 * np.sin(1.3 * ts), "linear_acceleration.y": 0.1 * np.cos(0.7 * ts),
                         "linear_acceleration.z": 9.81 + 0.05 * np.sin(5 * ts)})
            q = yaw_quaternion(0.8 * (1 - np.cos(0.5 * ts)) + 0.3 * ts)
            if flip_quaternions:
                q = q * rng.choice([-1.0, 1.0], size=len(q))[:, None]
            for k, c in enumerate("wxyz"):
                cols[f"orientation.{c}"] = q[:, k]
            values = np.stack([cols[f] for f in fields], axis=1)
        elif signal is not None:
            values = signal(ts, len(fields))
        else:
            lo = np.asarray(getattr(s, "lo", None) or [-1.0] * len(fields))
            hi = np.asarray(getattr(s, "hi", None) or [1.0] * len(fields))
            ph = rng.uniform(0, 2 * np.pi, len(fields))
            fr = rng.uniform(0.1, 1.0, len(fields))
            values = (lo + hi) / 2 + 0.4 * (hi - lo) * np.sin(ts[:, None] * fr + ph)
        streams[s.name] = Stream(s.name, s.topic, "synthetic", t, values.astype(np.float64), tuple(fields))
    meta = RecordingMeta(path=Path(f"synthetic-{seed}.mcap"), format="synthetic",
                         start_ns=START_NS, end_ns=START_NS + int(duration_s * 1e9))
    return Recording(streams=streams, annotations=annotations or Annotations.empty(), meta=meta)


def script_annotations(duration_s: float, step_s: float = 4.0,
                       labels: Sequence[str] = ("standing", "forward", "standing", "rotate_cw")) -> Annotations:
    n = int(duration_s // step_s)
    t = START_NS + (np.arange(n) * step_s * 1e9).astype(np.int64) + 250_000_000
    return Annotations(t, tuple(labels[k % len(labels)] for k in range(n)), "/activity/commanded")


def write_mcap(rec: Recording, profile: Profile, path: Path) -> Path:
    """Write a synthetic recording as a real ROS 2 MCAP (header stamps = reading times)."""
    from proprio_logs.writers import RecordingWriter

    msgs: list[tuple[int, str, str, dict]] = []
    for s in profile.sensors:
        st = rec.streams[s.name]
        for t, v in zip(st.t_ns.tolist(), st.values):
            if isinstance(s, ImuSensor):
                d = dict(zip(st.fields, v.tolist()))
                msg = {k: {c: d.get(f"{k}.{c}", 0.0) for c in ("wxyz" if k == "orientation" else "xyz")}
                       for k in ("angular_velocity", "linear_acceleration", "orientation")}
                msgs.append((t, s.topic, "sensor_msgs/msg/Imu", msg))
            else:
                field = getattr(s, "field", "position")
                msgs.append((t, s.topic, "sensor_msgs/msg/JointState", {"name": list(st.fields), field: v}))
    for t, label in zip(rec.annotations.t_ns.tolist(), rec.annotations.labels):
        msgs.append((t, "/activity/commanded", "std_msgs/msg/String", {"data": label}))
    msgs.sort(key=lambda m: m[0])
    with RecordingWriter(path) as w:
        for t, topic, typ, msg in msgs:
            w.write(topic, typ, t, msg, log_time_ns=t + 1_000_000)
    return path


def assert_equal_to_rounding(actual: np.ndarray, desired: np.ndarray, rel: float = 1e-12) -> None:
    """``actual`` equals ``desired`` within ``rel`` of their largest magnitude (at least 1), NaNs
    in the same places: batch and streaming fusion sum the IMU low-pass in different orders
    (`fusion.filters.lfilter` vs the recursion), and ``high = raw - low`` keeps the rounding of
    ``raw``'s magnitude, not its own."""
    actual, desired = np.atleast_2d(actual), np.atleast_2d(desired)
    np.testing.assert_array_equal(np.isnan(actual), np.isnan(desired))
    scale = max(float(np.nanmax(np.abs(desired), initial=0.0)), 1.0)
    np.testing.assert_allclose(actual, desired, rtol=0, atol=rel * scale)
