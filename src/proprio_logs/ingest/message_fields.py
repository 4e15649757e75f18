"""What a recording's messages hold: the first message of each topic, the fields an IMU fills
and the numeric fields of any message, as the field paths a ``fields`` sensor reads.

Decoded messages come as rosbags dataclasses, mcap_ros2 namespaces (``__slots__``), protobuf
messages or JSON dicts (`proprio_logs.ingest.fields`); the walk below reads all of them. What is
never a reading is left out: headers and time stamps (a clock, not the body), covariances (the
driver's constants) and long arrays (camera, range or point data, not proprioception).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs.ingest.fields import get, getter
from proprio_logs.ingest.formats import open_source

MAX_ARRAY = 64
"""Longest array whose elements are drafted one attribute each (a wrench has 6 values, a
manipulator's currents a few dozen); a longer one is image, range or point data."""

TIME_PARTS = frozenset({"sec", "nanosec", "secs", "nsecs", "nsec"})
SKIPPED_FIELDS = frozenset({"header", "stamp"})


@dataclass
class NumericFields:
    """Field paths of a message's numbers (``wrench.force.x``, ``data[3]``) and what was left out."""

    paths: list[str] = field(default_factory=list)
    left_out: list[str] = field(default_factory=list)


def _children(obj: Any) -> list[tuple[str, Any]] | None:
    """A message's fields as (name, value), or None for a value that is no message."""
    if isinstance(obj, dict):
        return [(str(k), v) for k, v in obj.items()]
    if hasattr(obj, "__dataclass_fields__"):  # rosbags: its fields, and the type's constants (UPPER_CASE)
        return [(k, getattr(obj, k)) for k in obj.__dataclass_fields__ if not k.startswith("__") and not k.isupper()]
    descriptor = getattr(obj, "DESCRIPTOR", None)
    if descriptor is not None and hasattr(descriptor, "fields"):
        return [(f.name, getattr(obj, f.name)) for f in descriptor.fields]
    slots = getattr(obj, "__slots__", None)
    if slots and not isinstance(slots, str):
        return [(k, getattr(obj, k)) for k in slots if hasattr(obj, k)]
    if hasattr(obj, "__dict__") and not callable(obj):
        return [(k, v) for k, v in vars(obj).items() if not k.startswith("_")]
    return None


def _is_number(v: Any) -> bool:
    return isinstance(v, (bool, int, float, np.number, np.bool_))


def _is_sequence(v: Any) -> bool:
    if isinstance(v, (str, bytes, dict)):
        return isinstance(v, bytes)
    return isinstance(v, (list, tuple, np.ndarray, bytearray)) or (
        hasattr(v, "__len__") and hasattr(v, "__getitem__") and _children(v) is None
    )


def numeric_fields(msg: Any, *, under: str = "") -> NumericFields:
    """Every numeric leaf of ``msg`` (or of its field ``under``, a path), by path, in field order.

    Left out, with a note each: headers and stamps, ``*covariance*`` fields, time parts
    (``sec``/``nanosec``) and arrays longer than `MAX_ARRAY`.
    """
    out = NumericFields()
    start = msg
    if under:
        try:
            start = getter(under)(msg)
        except (AttributeError, IndexError, KeyError, TypeError):
            return out
    _walk(start, under, out, 0)
    return out


def _walk(v: Any, path: str, out: NumericFields, depth: int) -> None:
    if depth > 16:
        return
    if _is_number(v):
        out.paths.append(path)
        return
    if _is_sequence(v):
        n = len(v)
        if n > MAX_ARRAY:
            out.left_out.append(f"{path} ({n} values: more than {MAX_ARRAY}, no proprioceptive reading)")
            return
        for i in range(n):
            _walk(v[i], f"{path}[{i}]", out, depth + 1)
        return
    kids = _children(v)
    if kids is None:
        return  # strings and anything else without numbers
    for name, child in kids:
        if name in SKIPPED_FIELDS or name in TIME_PARTS:
            continue
        sub = f"{path}.{name}" if path else name
        if "covariance" in name:
            out.left_out.append(f"{sub} (a covariance: the driver's constants, no reading)")
            continue
        _walk(child, sub, out, depth + 1)


def first_messages(path: Path, topics: set[str]) -> dict[str, Any]:
    """The first decoded message of each of ``topics`` (topic -> message)."""
    src = open_source(path)
    try:
        first: dict[str, Any] = {}
        for batch in src.batches(topics):
            if batch.channel.topic not in first:
                first[batch.channel.topic] = src.decoder(batch.channel)(batch.data(0))
                if len(first) == len(topics):
                    break
        return first
    finally:
        src.close()


IMU_FIELDS = ("angular_velocity", "linear_acceleration", "orientation")


def imu_filled(msg: Any) -> tuple[str, ...]:
    """The fields an Imu message fills: not marked absent (covariance[0] = -1, the ROS
    convention for "no estimate") and not all zero (a zero quaternion is no orientation)."""
    filled = []
    for f in IMU_FIELDS:
        try:
            vec = [float(get(get(msg, f), c)) for c in ("wxyz" if f == "orientation" else "xyz")]
        except AttributeError:
            continue
        try:
            cov = float(list(get(msg, f"{f}_covariance"))[0])
        except (AttributeError, IndexError):
            cov = 0.0
        if cov != -1.0 and any(v != 0.0 for v in vec):
            filled.append(f)
    return tuple(filled)
