"""The built-in sensor kinds (`proprio_logs.profiles.kinds`): ``joint_state``, ``imu``, ``fields``.

Each is one frozen dataclass: its fields, TOML keys, parser and rendering, the ingest stream's
columns and the attributes made of them. A wheel is no kind of its own: ``profile init`` drafts
wheel velocities as a ``joint_state`` sensor named ``wheel``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Self

from proprio_logs.limits import MAX_ITEMS, MAX_RATE_HZ, in_range
from proprio_logs.profiles.kinds import Common, Resample, Sensor, Summary, sensor_kind
from proprio_logs.profiles.table import Table

VECTOR_SUFFIXES = ("X", "Y", "Z")
QUATERNION_SUFFIXES = ("W", "X", "Y", "Z")

ImuField = Literal["angular_velocity", "linear_acceleration", "orientation"]
# What an IMU output computes from its field:
#   raw    the vector as measured (X, Y, Z) or the quaternion (W, X, Y, Z)
#   low    low-pass part of the field (causal filter at cutoff_hz): gravity for acceleration
#   high   the field minus its low-pass part: the robot's own motion
#   euler  orientation as roll/pitch/yaw angles (X, Y, Z), radians
ImuTransform = Literal["raw", "low", "high", "euler"]
IMU_FIELDS = ("angular_velocity", "linear_acceleration", "orientation")
TRANSFORMS = ("raw", "low", "high", "euler")
JOINT_FIELDS = ("position", "velocity", "effort")


@sensor_kind
@dataclass(frozen=True)
class JointStateSensor(Sensor):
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

    keys = ("field", "prefix", "names", "lo", "hi", "index")
    collector = "joint_state"

    @classmethod
    def parse(cls, c: Table, common: Common) -> Self:
        need = "'position', 'velocity' or 'effort'"
        field_ = c.get("field", str, need, "position")
        if field_ not in JOINT_FIELDS:
            raise c.fail("field", need)
        names = c.str_list("names")
        assert names is not None
        if len(set(names)) != len(names):
            raise c.fail("names", "a list of distinct joint names")
        lo, hi = c.ranges(len(names), required=True)
        assert lo is not None and hi is not None
        index = c.get("index", list, "a list of array indices, one per name", None)
        if index is not None:
            ok = all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x < MAX_ITEMS for x in index)
            if len(index) != len(names) or not ok:
                raise c.fail("index", f"a list of {len(names)} non-negative integers (each below {MAX_ITEMS:,})")
            index = tuple(index)
        prefix = c.get("prefix", str, "a string", "")
        return cls(**common, field=field_, names=names, prefix=prefix, lo=lo, hi=hi, index=index)

    def table(self) -> dict[str, Any]:
        d: dict[str, Any] = {"field": self.field, "prefix": self.prefix, "names": self.names}
        return d | {"lo": self.lo, "hi": self.hi} | ({} if self.index is None else {"index": self.index})

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return tuple(self.prefix + n for n in self.names)

    @property
    def raw_fields(self) -> tuple[str, ...]:
        """Column names of the ingest `Stream`: the joint names."""
        return self.names

    @property
    def scaling(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return self.lo, self.hi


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

    @classmethod
    def parse(cls, oc: Table) -> ImuOutput:
        oc.only(("field", "name", "transform", "cutoff_hz"))
        f = oc.get("field", str, f"one of {IMU_FIELDS}")
        if f not in IMU_FIELDS:
            raise oc.fail("field", f"one of {IMU_FIELDS}")
        tr = oc.get("transform", str, f"one of {TRANSFORMS}", "raw")
        if tr not in TRANSFORMS:
            raise oc.fail("transform", f"one of {TRANSFORMS}")
        if tr == "euler" and f != "orientation":
            raise oc.fail("transform", "'euler' only for field 'orientation'")
        need = f"a positive number (Hz) of at most {MAX_RATE_HZ:g} for a 'low' or 'high' output"
        cutoff = oc.get("cutoff_hz", (int, float), need, None)
        if (tr in ("low", "high") and cutoff is None) or (
            cutoff is not None and not in_range(cutoff, 0.0, MAX_RATE_HZ, lo_open=True)
        ):
            raise oc.fail("cutoff_hz", need)
        name = oc.get("name", str, "an attribute name prefix")
        return cls(field=f, name=name, transform=tr, cutoff_hz=None if cutoff is None else float(cutoff))

    def table(self) -> dict[str, Any]:
        d: dict[str, Any] = {"field": self.field, "name": self.name, "transform": self.transform}
        return d | ({} if self.cutoff_hz is None else {"cutoff_hz": self.cutoff_hz})


@sensor_kind
@dataclass(frozen=True)
class ImuSensor(Sensor):
    """``sensor_msgs/Imu`` readings turned into the profile's IMU attributes."""

    name: str
    topic: str
    outputs: tuple[ImuOutput, ...]
    kind: Literal["imu"] = "imu"
    resample: Resample = "interp"
    summary: Summary | None = None

    keys = ("outputs",)
    collector = "imu"
    preprocessor = "imu"

    @classmethod
    def parse(cls, c: Table, common: Common) -> Self:
        raw = c.get("outputs", list, "a list of IMU outputs")
        outputs = tuple(ImuOutput.parse(Table(o, f"{c.where}outputs[{k}].", c.source)) for k, o in enumerate(raw))
        if not outputs:
            raise c.fail("outputs", "a non-empty list of IMU outputs")
        return cls(**common, outputs=outputs)

    def table(self) -> dict[str, Any]:
        return {"outputs": [o.table() for o in self.outputs]}

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return tuple(a for o in self.outputs for a in o.attributes)

    @property
    def raw_fields(self) -> tuple[str, ...]:
        """Column names of the ingest `Stream`: every component of the fields used."""
        used = {o.field for o in self.outputs}
        cols: list[str] = []
        for f in IMU_FIELDS:
            if f in used:
                sfx = "wxyz" if f == "orientation" else "xyz"
                cols += [f"{f}.{c}" for c in sfx]
        return tuple(cols)

    def attribute_parts(self) -> tuple[tuple[str, tuple[str, ...]], ...]:
        """Per output, its field's part (``acceleration``, ``angular_velocity``, ``orientation``)."""
        return tuple(
            (
                "acceleration" if o.field == "linear_acceleration" else o.field,
                o.attributes + (self.summary.names(o.attributes) if self.summary is not None else ()),
            )
            for o in self.outputs
        )


@sensor_kind
@dataclass(frozen=True)
class FieldsSensor(Sensor):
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

    keys = ("paths", "names", "lo", "hi")

    @classmethod
    def parse(cls, c: Table, common: Common) -> Self:
        paths = c.str_list("paths")
        assert paths is not None
        names = c.str_list("names", None) or paths
        if len(names) != len(paths):
            raise c.fail("names", f"a list of {len(paths)} names, one per path")
        lo, hi = c.ranges(len(paths), required=False)
        return cls(**common, paths=paths, names=names, lo=lo, hi=hi)

    def table(self) -> dict[str, Any]:
        d: dict[str, Any] = {"paths": self.paths, "names": self.names}
        return d | ({} if self.scaling is None else {"lo": self.lo, "hi": self.hi})

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return self.names

    @property
    def raw_fields(self) -> tuple[str, ...]:
        return self.paths

    @property
    def scaling(self) -> tuple[tuple[float, ...], tuple[float, ...]] | None:
        return None if self.lo is None or self.hi is None else (self.lo, self.hi)
