"""Typed, frozen profile model. Built only by `proprio_logs.profiles.loader`."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Literal

BASE_TWIST: dict[str, tuple[float, float, float]] = {
    "standing": (0.0, 0.0, 0.0),
    "forward": (1.0, 0.0, 0.0),
    "backward": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
    "rotate_cw": (0.0, 0.0, -1.0),
    "rotate_ccw": (0.0, 0.0, 1.0),
}
"""Unit base twist (vx, vy, wz; ROS axes: x forward, y left, z up) of the standard activity classes."""

VECTOR_SUFFIXES = ("X", "Y", "Z")
QUATERNION_SUFFIXES = ("W", "X", "Y", "Z")

ImuField = Literal["angular_velocity", "linear_acceleration", "orientation"]
# What an IMU output computes from its field:
#   raw    the vector as measured (X, Y, Z) or the quaternion (W, X, Y, Z)
#   low    low-pass part of the field (causal filter at cutoff_hz): gravity for acceleration
#   high   the field minus its low-pass part: the robot's own motion
#   euler  orientation as roll/pitch/yaw angles (X, Y, Z), radians
ImuTransform = Literal["raw", "low", "high", "euler"]
# How a sensor goes onto the grid:
#   interp  linear interpolation between the readings that bracket each grid time (the method's)
#   mean    the mean of the readings in each grid step (t_i - period, t_i]; interp where it has none
Resample = Literal["interp", "mean"]

SUMMARY_STATS = ("rms", "std", "range")
"""Statistics a `Summary` may name (`proprio_logs.fusion.summaries`), in their column order."""


@dataclass(frozen=True)
class Summary:
    """Per-step summaries of a fast stream: for each of the sensor's attributes ``a``, the
    ``stats`` (``a_rms``, ``a_std``, ``a_range``) and log band energies (``a_band0`` ... for
    the bands between consecutive ``bands_hz`` edges) of its readings in ``(t_i - window_s, t_i]``."""

    window_s: float
    stats: tuple[str, ...] = SUMMARY_STATS
    bands_hz: tuple[float, ...] = ()

    def names(self, attributes: tuple[str, ...]) -> tuple[str, ...]:
        """The summary columns of ``attributes``, attribute by attribute: stats, then bands."""
        bands = tuple(f"band{k}" for k in range(max(len(self.bands_hz) - 1, 0)))
        return tuple(f"{a}_{s}" for a in attributes for s in (*self.stats, *bands))


class _Summarised:
    """``attributes``: the values the preprocessor makes (``value_attributes``), then the
    summary columns of them where the sensor declares a ``summary``."""

    summary: Summary | None

    @property
    def value_attributes(self) -> tuple[str, ...]:
        raise NotImplementedError

    @property
    def attributes(self) -> tuple[str, ...]:
        base = self.value_attributes
        return base + (self.summary.names(base) if self.summary is not None else ())


@dataclass(frozen=True)
class ImuOutput:
    """One group of IMU attributes, named ``name + suffix`` (``BaseAngularVelocityX`` ...)."""

    field: ImuField
    name: str
    transform: ImuTransform = "raw"
    cutoff_hz: float | None = None

    @property
    def suffixes(self) -> tuple[str, ...]:
        if self.field == "orientation" and self.transform == "raw":
            return QUATERNION_SUFFIXES
        return VECTOR_SUFFIXES

    @property
    def attributes(self) -> tuple[str, ...]:
        return tuple(self.name + s for s in self.suffixes)


@dataclass(frozen=True)
class JointStateSensor(_Summarised):
    """Joint values from ``sensor_msgs/JointState`` matched by joint name.

    ``index`` (optional) gives, per name, the array index to read instead, for recordings whose
    names are empty or wrong (the simulated-vs-real order problem, thesis table A.1).
    ``lo``/``hi`` scale each joint to the unit range ``[0, 1]``.
    """

    name: str
    topic: str
    field: Literal["position", "velocity", "effort"]
    names: tuple[str, ...]
    prefix: str
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    index: tuple[int, ...] | None = None
    kind: Literal["joint_state"] = "joint_state"
    resample: Resample = "interp"
    summary: Summary | None = None

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return tuple(self.prefix + n for n in self.names)

    @property
    def raw_fields(self) -> tuple[str, ...]:
        """Column names of the ingest `Stream`: the joint names."""
        return self.names


@dataclass(frozen=True)
class ImuSensor(_Summarised):
    """``sensor_msgs/Imu`` readings turned into the profile's IMU attributes."""

    name: str
    topic: str
    outputs: tuple[ImuOutput, ...]
    kind: Literal["imu"] = "imu"
    resample: Resample = "interp"
    summary: Summary | None = None

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return tuple(a for o in self.outputs for a in o.attributes)

    @property
    def raw_fields(self) -> tuple[str, ...]:
        """Column names of the ingest `Stream`: every component of the fields used."""
        used = {o.field for o in self.outputs}
        cols: list[str] = []
        for f in ("angular_velocity", "linear_acceleration", "orientation"):
            if f in used:
                sfx = "wxyz" if f == "orientation" else "xyz"
                cols += [f"{f}.{c}" for c in sfx]
        return tuple(cols)


@dataclass(frozen=True)
class FieldsSensor(_Summarised):
    """Any numeric fields of any message type, by path (``motor.current[3]``, ``data[0]``).

    ``lo``/``hi`` (optional) scale each attribute to ``[0, 1]``; without them values pass as-is.
    """

    name: str
    topic: str
    paths: tuple[str, ...]
    names: tuple[str, ...]
    lo: tuple[float, ...] | None = None
    hi: tuple[float, ...] | None = None
    kind: Literal["fields"] = "fields"
    resample: Resample = "interp"
    summary: Summary | None = None

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return self.names

    @property
    def raw_fields(self) -> tuple[str, ...]:
        return self.paths


Sensor = JointStateSensor | ImuSensor | FieldsSensor


@dataclass(frozen=True)
class AnnotationSpec:
    """Where the commanded activity is: a ``std_msgs/String`` topic, or a field of a JSON channel."""

    topic: str
    field: str = "data"


@dataclass(frozen=True)
class Profile:
    """A robot profile. ``attributes`` is the fused column order: sensors in profile order."""

    name: str
    rate_hz: float
    classes: tuple[str, ...]
    sensors: tuple[Sensor, ...]
    annotation: AnnotationSpec | None = None
    description: str = ""
    time_source: Literal["header", "log", "publish"] = "header"
    max_gap_factor: float = 3.0
    trim_s: float = 0.5
    standing_class: str | None = "standing"
    """The rest class (None: the classes have none, as an arm-behaviour data set)."""
    twist: tuple[tuple[str, tuple[float, float, float]], ...] = ()
    """Per class, the unit base twist (vx, vy, wz) it commands, for the physical cross-check
    (classes named like the standard ones need no entry, see `base_twist`)."""
    source: str = field(default="", compare=False)
    text: str = field(default="", compare=False, repr=False)
    """The TOML text the profile was parsed from ("" when built otherwise); models embed it."""

    @property
    def base_twist(self) -> dict[str, tuple[float, float, float]]:
        """class -> unit base twist: the profile's ``[twist]`` table, and `BASE_TWIST` for the
        classes it leaves out that are named like the standard ones."""
        return {c: BASE_TWIST[c] for c in self.classes if c in BASE_TWIST} | dict(self.twist)

    @property
    def motion_classes(self) -> frozenset[str]:
        """The classes that are base motion: those with a base twist (`base_twist`), and the
        rest class where any class has one. Deviation kinds name base motion only between these."""
        twist = self.base_twist
        moving = {c for c, v in twist.items() if any(v)}
        if not moving:
            return frozenset()
        rest = {self.standing_class} if self.standing_class is not None else set()
        return frozenset(set(twist) | rest)

    @property
    def attributes(self) -> tuple[str, ...]:
        return tuple(a for s in self.sensors for a in s.attributes)

    @property
    def topics(self) -> tuple[str, ...]:
        t = [s.topic for s in self.sensors]
        if self.annotation:
            t.append(self.annotation.topic)
        return tuple(dict.fromkeys(t))

    def sensor(self, name: str) -> Sensor:
        for s in self.sensors:
            if s.name == name:
                return s
        raise KeyError(name)

    def attribute_groups(self) -> dict[str, tuple[str, ...]]:
        """Attributes by sensor name and, for IMUs, by IMU part (for ablation studies).

        Keys: each sensor's name (``joint``, ``imu``, ``current``), plus ``acceleration``,
        ``angular_velocity`` and ``orientation`` for the IMU outputs of those fields.
        """
        groups: dict[str, tuple[str, ...]] = {s.name: s.attributes for s in self.sensors}
        parts: dict[str, list[str]] = {}
        for s in self.sensors:
            if isinstance(s, ImuSensor):
                for o in s.outputs:
                    key = "acceleration" if o.field == "linear_acceleration" else o.field
                    parts.setdefault(key, []).extend(o.attributes)
                    if s.summary is not None:
                        parts[key].extend(s.summary.names(o.attributes))
        groups.update({k: tuple(v) for k, v in parts.items()})
        return groups

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("source")
        d.pop("text")
        if not d["twist"]:  # profiles without a [twist] table keep the hash they had before it existed
            d.pop("twist")
        for s in d["sensors"]:  # and sensors resampled by interpolation (the default) theirs
            if s["resample"] == "interp":
                s.pop("resample")
            if s["summary"] is None:  # and sensors without summaries theirs
                s.pop("summary")
        return d

    @property
    def hash(self) -> str:
        """sha256 of the profile's content (not its file path): models record it."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()
