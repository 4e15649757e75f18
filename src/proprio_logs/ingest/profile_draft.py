"""A starting profile (TOML text) from a recording's topics, for `proprio-logs profile init`.

JointState topics become ``joint_state`` sensors (effort-only or ``*current*`` topics read
``effort``, others ``position``) with the names of their first message; Imu topics an ``imu``
sensor with the reference method's four outputs; Float32/Float64MultiArray topics a
``fields`` sensor over ``data[i]``; a String topic (preferably ``*command*``/``*activity*``)
the annotation. Scaling ranges are the observed minimum and maximum widened by `MARGIN`; IMU
outputs only for the fields the recording fills (`imu_filled`). Wheels (joints named ``*wheel*``,
or whose angle spans more than a turn in the recording) turn without bound, so their angle is no
attribute: they become a ``wheel`` sensor of their velocities (when the topic has them).
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs.errors import ProfileError
from proprio_logs.ingest.fields import get
from proprio_logs.ingest.formats import open_source
from proprio_logs.ingest.recording import open_recording, read_labels
from proprio_logs.profiles.loader import parse_profile
from proprio_logs.profiles.model import BASE_TWIST
from proprio_logs.profiles.render import toml_value

MEAN_FACTOR = 10
"""A stream at this many times the grid rate or more is drafted with ``resample = "mean"``."""

DEFAULT_CLASSES = ("standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw")


def _kind(msgtype: str) -> str:
    base = re.split(r"[/.]", msgtype)[-1]
    return {
        "JointState": "joint_state",
        "Imu": "imu",
        "Float32MultiArray": "array",
        "Float64MultiArray": "array",
        "String": "string",
    }.get(base, "")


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


def _camel(topic: str) -> str:
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[^A-Za-z0-9]+", topic) if p)


MARGIN = 0.1
"""Share of the observed span added below and above it: other recordings reach a little further."""


def _ranges(values: np.ndarray) -> tuple[list[float], list[float]]:
    lo = np.nanmin(values, axis=0) if len(values) else np.zeros(values.shape[1])
    hi = np.nanmax(values, axis=0) if len(values) else np.ones(values.shape[1])
    lo = np.where(np.isfinite(lo), lo, 0.0)
    hi = np.where(np.isfinite(hi), hi, 1.0)
    same = hi - lo < 1e-9
    lo, hi = np.where(same, lo - 1.0, lo), np.where(same, hi + 1.0, hi)
    span = hi - lo
    lo, hi = lo - MARGIN * span, hi + MARGIN * span
    return [math.floor(v * 1e4) / 1e4 for v in lo], [math.ceil(v * 1e4) / 1e4 for v in hi]


def draft_profile(path: Path | str, *, name: str | None = None) -> str:
    """TOML text of a valid profile for ``path`` (raises `ProfileError` if nothing is usable)."""
    from proprio_logs.ingest.recording import inspect

    path = Path(path)
    meta = inspect(path)
    kinds = {t: _kind(i.type) for t, i in meta.topics.items() if i.count > 0}
    wanted = {t for t, k in kinds.items() if k}
    first = first_messages(path, wanted) if wanted else {}
    sensors: list[dict[str, Any]] = []
    used: set[str] = set()

    def sensor_name(preferred: str, topic: str) -> str:
        n = preferred if preferred not in used else re.sub(r"\W+", "_", topic.strip("/")) or preferred
        used.add(n)
        return n

    for topic in sorted(t for t, k in kinds.items() if k == "joint_state"):
        msg = first[topic]
        names = [str(n) for n in get(msg, "name")]
        if not names or len(set(names)) != len(names):
            continue
        has = {f: len(get(msg, f)) == len(names) for f in ("position", "velocity", "effort")}
        is_current = "current" in topic or (has["effort"] and not has["position"])
        field = "effort" if is_current else "position"
        if not has[field]:
            continue
        sname = sensor_name("current" if is_current else "joint", topic)
        sensors.append(
            {
                "name": sname,
                "kind": "joint_state",
                "topic": topic,
                "field": field,
                "prefix": "c_" if is_current else "j_",
                "names": names,
            }
        )
        if not is_current and has["velocity"]:  # read once, to propose wheel velocities (`_split_wheels`)
            sensors.append(
                {
                    "name": f"{sname}{PROBE}",
                    "kind": "joint_state",
                    "topic": topic,
                    "field": "velocity",
                    "prefix": "v_",
                    "names": names,
                }
            )
    for topic in sorted(t for t, k in kinds.items() if k == "imu"):
        base = _camel(topic) or "Imu"
        filled = imu_filled(first[topic])
        outputs = [
            o
            for o in (
                {"field": "angular_velocity", "name": f"{base}AngularVelocity"},
                {
                    "field": "linear_acceleration",
                    "name": f"{base}LinearAccelerationHigh",
                    "transform": "high",
                    "cutoff_hz": 0.3,
                },
                {
                    "field": "linear_acceleration",
                    "name": f"{base}LinearAccelerationLow",
                    "transform": "low",
                    "cutoff_hz": 0.3,
                },
                {"field": "orientation", "name": f"{base}Orientation"},
            )
            if o["field"] in filled
        ]
        if outputs:  # only what the recording fills: an absent orientation would void every row
            sensors.append({"name": sensor_name("imu", topic), "kind": "imu", "topic": topic, "outputs": outputs})
    for topic in sorted(t for t, k in kinds.items() if k == "array"):
        n = len(get(first[topic], "data"))
        if n:
            base = _camel(topic)
            sensors.append(
                {
                    "name": sensor_name("array", topic),
                    "kind": "fields",
                    "topic": topic,
                    "paths": [f"data[{i}]" for i in range(n)],
                    "names": [f"{base}{i}" for i in range(n)],
                }
            )
    if not sensors:
        raise ProfileError(
            f"{path} has no JointState, Imu or Float32/64MultiArray topic with data to start a profile from; "
            f"its topics are {sorted(meta.topics)}. Write the profile by hand (see the shipped pepper.toml)."
        )
    # the reference order: joint positions, IMU, motor currents, then anything else
    rank = {"joint_state": 0, "imu": 1, "fields": 3}
    sensors.sort(key=lambda s: rank[s["kind"]] + (1.5 if s.get("field") == "effort" else 0))
    strings = sorted(t for t, k in kinds.items() if k == "string")
    annotation = next((t for t in strings if "command" in t or "activity" in t), strings[0] if strings else None)
    classes = list(DEFAULT_CLASSES)
    if annotation is not None:
        seen = list(dict.fromkeys(read_labels(path, annotation).labels))
        if len(seen) >= 2 and not set(seen) <= set(DEFAULT_CLASSES):
            classes = seen
    # observed ranges, read with a provisional profile
    provisional = _profile_dict(name or path.name.split(".")[0] or "robot", classes, sensors, annotation)
    for s in provisional["sensors"]:
        if s["kind"] != "imu":
            n = len(s["names"]) if s["kind"] == "joint_state" else len(s["paths"])
            s["lo"], s["hi"] = [-1.0] * n, [1.0] * n
    rec = open_recording(path, parse_profile(provisional, source=str(path)))
    for s in sensors:
        if s["kind"] != "imu":
            s["lo"], s["hi"] = _ranges(rec.streams[s["name"]].values)
        t = rec.streams[s["name"]].t_ns
        if len(t) > 1 and 1e9 / float(np.median(np.diff(t))) >= MEAN_FACTOR * provisional["rate_hz"]:
            s["resample"] = "mean"  # much faster than the grid: average each step, not point-sample it
    sensors = _split_wheels(sensors, {s["name"]: rec.streams[s["name"]].values for s in sensors}, sensor_name)
    data = _profile_dict(provisional["name"], classes, sensors, annotation)
    text = to_toml(data, path)
    parse_profile(tomllib.loads(text), source=f"draft for {path}")  # the draft must load
    return text


PROBE = "__velocity"
"""Suffix of the provisional velocity sensor beside each joint-position sensor (never drafted)."""


def _split_wheels(sensors: list[dict[str, Any]], values: dict[str, np.ndarray], sensor_name) -> list[dict[str, Any]]:
    """``sensors`` with each position sensor's wheels (named ``*wheel*``, or spanning more than a
    turn: unbounded) moved into a ``wheel`` velocity sensor on the same topic, ranged from the
    provisional velocity read; without velocities they are left out. Probes removed."""
    out = []
    for s in sensors:
        if s["name"].endswith(PROBE):
            continue
        out.append(s)
        if s["kind"] != "joint_state" or s["field"] != "position":
            continue
        v = values[s["name"]]
        span = np.nanmax(v, axis=0) - np.nanmin(v, axis=0) if len(v) else np.zeros(len(s["names"]))
        wheels = [i for i, n in enumerate(s["names"]) if "wheel" in n.lower() or span[i] > 2 * math.pi]
        if not wheels or len(wheels) == len(s["names"]):
            continue
        keep = [i for i in range(len(s["names"])) if i not in wheels]
        wheel_names = [s["names"][i] for i in wheels]
        for k in ("names", "lo", "hi"):
            s[k] = [s[k][i] for i in keep]
        probe = values.get(s["name"] + PROBE)
        if probe is not None:
            lo, hi = _ranges(probe[:, wheels])
            out.append(
                {
                    "name": sensor_name("wheel", s["topic"] + "/wheels"),
                    "kind": "joint_state",
                    "topic": s["topic"],
                    "field": "velocity",
                    "prefix": "w_",
                    "names": wheel_names,
                    "lo": lo,
                    "hi": hi,
                }
            )
    return out


def _profile_dict(
    name: str, classes: list[str], sensors: list[dict[str, Any]], annotation: str | None
) -> dict[str, Any]:
    d: dict[str, Any] = {
        "name": re.sub(r"[^A-Za-z0-9_-]+", "_", name),
        "description": "",
        "rate_hz": 10,
        "classes": classes,
        "standing_class": "standing" if "standing" in classes else "",
        "time_source": "header",
        "max_gap_factor": 3.0,
        "trim_s": 0.5,
        "sensors": [dict(s) for s in sensors],
    }
    if annotation is not None:
        d["annotation"] = {"topic": annotation, "field": "data"}
    return d


def to_toml(d: dict[str, Any], source: Path) -> str:
    lines = [
        f"# Starting profile drafted by `proprio-logs profile init {source}`; every key: docs/profiles.md.",
        f"# Ranges (lo/hi) are the values observed in that recording widened by {100 * MARGIN:.0f}% each side.",
        "# Published joint limits can clip real readings (data sets differ in sign conventions):",
        "# fusion warns with the count of clipped readings per joint if a range is too narrow.",
    ]
    for k, v in d.items():
        if k not in ("sensors", "annotation"):
            lines.append(f"{k} = {toml_value(v)}")
    if "annotation" in d:
        lines += ["", "[annotation]"] + [f"{k} = {toml_value(v)}" for k, v in d["annotation"].items()]
    own = [c for c in d["classes"] if c not in BASE_TWIST]
    if own:
        lines += [
            "",
            "# For the physical cross-check (wheeled bases): the unit base twist [vx, vy, wz] (ROS axes)",
            "# each class commands; classes named like the standard ones (forward, left, rotate_ccw...) need none.",
            "# [twist]",
        ] + [f"# {c} = [0.0, 0.0, 0.0]" for c in own]
    if any(s.get("resample") == "mean" for s in d["sensors"]):
        lines += [
            "",
            f'# resample = "mean": a stream at >= {MEAN_FACTOR}x the grid rate is averaged over each grid step',
            "# (noise averaged, vibration not aliased) instead of interpolated at the grid times.",
        ]
    for s in d["sensors"]:
        lines += ["", "[[sensors]]"]
        for k, v in s.items():
            if k == "outputs":
                lines.append("outputs = [\n" + "".join(f"    {toml_value(o)},\n" for o in v) + "]")
            else:
                lines.append(f"{k} = {toml_value(v)}")
    return "\n".join(lines) + "\n"
