"""What each topic of some recordings becomes in a drafted profile: its sensors, or why none
(for `proprio_logs.ingest.profile_draft`).

Two steps. `propose` reads a topic's first message in each recording and makes provisional
sensors that read every numeric field it has (JointState: position, velocity and effort; Imu:
its three fields; any other type: its numbers, `message_fields.numeric_fields`). After those
are read from every recording (`Stats`), `decide` keeps what is filled in every recording and
not constant over all of them, and makes the sensors:

* JointState: positions (``joint``), velocities (``velocity``), efforts (``current`` on a topic
  named ``*current*``, else ``effort``). Wheels (joints named ``*wheel*``, on a topic named so,
  or whose angle spans more than a turn in a recording) turn without bound: no angle, their
  velocities are the ``wheel`` sensor.
* Imu: the reference method's outputs of the fields it fills (an orientation only where the
  IMU estimates one).
* anything else: a ``fields`` sensor (``wrench``, ``twist``, ``odometry``, ``array``, else named
  after the topic); of an Odometry only the twist (its pose is a place in the world).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from proprio_logs.ingest.fields import get
from proprio_logs.ingest.message_fields import IMU_FIELDS, numeric_fields
from proprio_logs.profiles.kinds import SENSOR_KINDS, kind_keys

JS_FIELDS = ("position", "velocity", "effort")
TURN = 2 * math.pi
SHOWN = 6
"""Names listed in a sentence before "and N more"."""

SKIP_TYPES = {
    "Clock": "the clock, no reading",
    "Log": "log messages, no reading",
    "ParameterEvent": "parameter changes, no reading",
    "TFMessage": "the transform tree (a varying list of frames); read a frame you need with a fields sensor by hand",
    "DiagnosticArray": "diagnostics (key/value text)",
    "Image": "camera data, no proprioception",
    "CompressedImage": "camera data, no proprioception",
    "CameraInfo": "camera calibration, no reading",
    "PointCloud2": "range data, no proprioception",
    "LaserScan": "range data, no proprioception",
}
"""Message types that are never a body's reading (type name without package -> why)."""

FIELD_ROLES = {
    "Wrench": "wrench",
    "WrenchStamped": "wrench",
    "Twist": "twist",
    "TwistStamped": "twist",
    "TwistWithCovariance": "twist",
    "TwistWithCovarianceStamped": "twist",
    "Odometry": "odometry",
}
ROLE_PREFIX = {"joint": "j_", "wheel": "w_", "velocity": "v_", "current": "c_", "effort": "e_"}
ROLE_RANK = {"joint": 0, "wheel": 1, "velocity": 2, "imu": 3, "current": 4, "effort": 4}


def type_base(msgtype: str) -> str:
    """``sensor_msgs/msg/JointState`` -> ``JointState``."""
    return re.split(r"[/.]", msgtype)[-1]


def camel(text: str) -> str:
    """``/arm/imu`` -> ``ArmImu``, ``wrench.force.x`` -> ``WrenchForceX``."""
    return "".join(p[:1].upper() + p[1:] for p in re.split(r"[^A-Za-z0-9]+", text) if p)


def listed(names: Sequence[str]) -> str:
    """``a, b, c`` (up to `SHOWN`, then "and N more")."""
    more = f" and {len(names) - SHOWN} more" if len(names) > SHOWN else ""
    return ", ".join(names[:SHOWN]) + more


@dataclass
class Stats:
    """One provisional sensor's columns over all recordings: extremes, whether filled (finite
    somewhere) in every recording, the largest span within one; per recording the median rate."""

    lo: np.ndarray
    hi: np.ndarray
    filled: np.ndarray
    span: np.ndarray
    rates: list[float] = field(default_factory=list)

    @classmethod
    def empty(cls, d: int) -> Stats:
        return cls(np.full(d, np.inf), np.full(d, -np.inf), np.ones(d, dtype=bool), np.zeros(d))

    def add(self, values: np.ndarray, t_ns: np.ndarray) -> None:
        ok = np.isfinite(values)
        lo = np.where(ok, values, np.inf).min(axis=0, initial=np.inf)
        hi = np.where(ok, values, -np.inf).max(axis=0, initial=-np.inf)
        filled = ok.any(axis=0)
        self.lo, self.hi = np.minimum(self.lo, lo), np.maximum(self.hi, hi)
        self.filled &= filled
        self.span = np.maximum(self.span, np.where(filled, hi - lo, 0.0))
        if len(t_ns) > 1:
            self.rates.append(1e9 / float(np.median(np.diff(t_ns))))

    @property
    def rate_hz(self) -> float | None:
        return float(np.median(self.rates)) if self.rates else None

    def usable(self) -> np.ndarray:
        """Columns filled in every recording and not constant over all of them."""
        return self.filled & (self.hi > self.lo)

    def why_not(self, i: int) -> str:
        return "not filled in every recording" if not self.filled[i] else "constant over all recordings"


@dataclass
class Candidate:
    """A topic's provisional sensors (``tables``, by a provisional name) and what it read."""

    topic: str
    type: str
    kind: str
    tables: dict[str, dict[str, Any]]
    names: list[str] = field(default_factory=list)
    """Joint names (JointState) or field paths (fields)."""
    index: list[int] | None = None
    notes: list[str] = field(default_factory=list)


@dataclass
class SensorDraft:
    """One drafted sensor: its role (which names it), topic, table (without name) and a sentence."""

    role: str
    topic: str
    table: dict[str, Any]
    detail: str
    rate_hz: float | None
    name: str = ""


@dataclass
class Decision:
    """What a topic became: sensors, and the fields left out with why."""

    sensors: list[SensorDraft]
    left_out: list[str]


def propose(k: int, topic: str, msgtype: str, firsts: Sequence[Any]) -> Candidate | str:
    """Provisional sensors for ``topic`` from its first message in each recording, or why none."""
    base = type_base(msgtype)
    if base in SKIP_TYPES:
        return SKIP_TYPES[base]
    p = f"c{k}"
    if base == "JointState":
        return _propose_joints(p, topic, msgtype, firsts)
    if base == "Imu":
        outputs = [{"field": f, "name": f"{p}{f}"} for f in IMU_FIELDS]
        return Candidate(topic, msgtype, "imu", {p: {"name": p, "kind": "imu", "topic": topic, "outputs": outputs}})
    under = "data" if base.endswith("MultiArray") else "twist" if base == "Odometry" else ""
    per = [numeric_fields(m, under=under) for m in firsts]
    common = set.intersection(*(set(x.paths) for x in per))
    paths = [q for q in per[0].paths if q in common]
    notes = list(per[0].left_out)
    if base == "Odometry":
        notes.append("pose (the base's place in the world: unbounded, as a wheel angle)")
    if len(paths) < len(per[0].paths):
        notes.append(f"{listed([q for q in per[0].paths if q not in common])} (not in every recording)")
    if not paths:
        return "no numeric fields" + (f" (left out: {'; '.join(notes)})" if notes else "")
    table = {
        "name": p,
        "kind": "fields",
        "topic": topic,
        "paths": paths,
        "names": [f"{p}_{i}" for i in range(len(paths))],
    }
    return Candidate(topic, msgtype, "fields", {p: table}, names=paths, notes=notes)


def _lengths(msg: Any) -> dict[str, int]:
    out = {}
    for f in JS_FIELDS:
        try:
            out[f] = len(get(msg, f))
        except (AttributeError, TypeError):
            out[f] = 0
    return out


def _propose_joints(p: str, topic: str, msgtype: str, firsts: Sequence[Any]) -> Candidate | str:
    try:
        per_names = [[str(n) for n in get(m, "name")] for m in firsts]
    except (AttributeError, TypeError):
        per_names = [[] for _ in firsts]
    names0 = per_names[0]
    lens = [_lengths(m) for m in firsts]
    notes: list[str] = []
    index: list[int] | None = None
    if names0 and len(set(names0)) == len(names0):
        names = [n for n in names0 if all(n in ns for ns in per_names[1:])]
        if not names:
            return "its joint names differ between the recordings"
        if len(names) < len(names0):
            notes.append(f"joints {listed([n for n in names0 if n not in names])} (not in every recording)")
        fields = [f for f in JS_FIELDS if lens[0][f] == len(names0)]
    else:
        n = min(max(x.values()) for x in lens)
        if not n:
            return "no position, velocity or effort values"
        names, index = [str(i) for i in range(n)], list(range(n))
        notes.append("joint names empty or repeated: joints read by array index (index = [...]), named 0..n-1")
        fields = [f for f in JS_FIELDS if min(x[f] for x in lens) >= n]
    if not fields:
        return "no filled position, velocity or effort (each is empty in its first message)"
    tables = {}
    for f in fields:
        name = f"{p}{f[0]}"
        t: dict[str, Any] = {"name": name, "kind": "joint_state", "topic": topic, "field": f, "prefix": f"{name}_"}
        t |= {"names": names, "lo": [-1.0] * len(names), "hi": [1.0] * len(names)}
        if index is not None:
            t["index"] = index
        tables[name] = t
    return Candidate(topic, msgtype, "joint_state", tables, names=names, index=index, notes=notes)


MARGIN = 0.1
"""Share of the observed span added below and above it: other recordings reach a little further."""


def widen(lo: np.ndarray, hi: np.ndarray) -> tuple[list[float], list[float]]:
    """The scaling range of observed extremes: widened by `MARGIN` of the span each side (one
    each side where the span is zero), to 4 decimals outward."""
    same = hi - lo < 1e-9
    lo, hi = np.where(same, lo - 1.0, lo), np.where(same, hi + 1.0, hi)
    span = hi - lo
    lo, hi = lo - MARGIN * span, hi + MARGIN * span
    return [math.floor(v * 1e4) / 1e4 for v in lo], [math.ceil(v * 1e4) / 1e4 for v in hi]


def decide(c: Candidate, stats: dict[str, Stats], failed: dict[str, str]) -> Decision:
    """The sensors ``c`` gives from what the recordings hold (``failed``: provisional sensors
    that could not be read, with why)."""
    left = list(c.notes) + [f"{c.tables[n].get('field', 'its fields')} ({why})" for n, why in failed.items()]
    ok = {n: s for n, s in stats.items() if n not in failed}
    return _DECIDE.get(c.kind, _decide_fields)(c, ok, left)


def _decide_joints(c: Candidate, stats: dict[str, Stats], left: list[str]) -> Decision:
    by = {c.tables[n]["field"]: s for n, s in stats.items()}
    names = c.names
    pos = by.get("position")
    wheel_why: dict[int, str] = {}
    for i, n in enumerate(names):
        if "wheel" in c.topic.lower():
            wheel_why[i] = "on a topic named *wheel*"
        elif "wheel" in n.lower():
            wheel_why[i] = "named *wheel*"
        elif pos is not None and pos.filled[i] and pos.span[i] > TURN:
            wheel_why[i] = "its angle spans more than a turn"
    out: list[SensorDraft] = []

    def add(role: str, f: str, keep: list[int], why: str = "") -> None:
        s = by[f]
        lo, hi = widen(s.lo[keep], s.hi[keep])
        t: dict[str, Any] = {"kind": "joint_state", "topic": c.topic, "field": f, "names": [names[i] for i in keep]}
        t |= {"lo": lo, "hi": hi}
        if c.index is not None:
            t["index"] = [c.index[i] for i in keep]
        detail = f"{f} of {listed([names[i] for i in keep])}" + (f" (wheels: {why})" if why else "")
        out.append(SensorDraft(role, c.topic, t, detail, s.rate_hz))

    for f, s in by.items():
        usable = s.usable()
        gone: dict[str, list[str]] = {}
        for i in range(len(names)):
            if not usable[i] and not (f == "position" and i in wheel_why):
                gone.setdefault(s.why_not(i), []).append(names[i])
        for why, which in gone.items():
            left.append(f"{f} of {'every joint' if len(which) == len(names) else listed(which)} ({why})")
        if f == "position":
            wheels = [i for i in wheel_why if usable[i]]
            if wheels:
                has_v = "velocity" in by and any(by["velocity"].usable()[i] for i in wheels)
                instead = "their velocities instead" if has_v else "no velocities to read instead"
                left.append(f"position of {listed([names[i] for i in wheels])} (wheels turn without bound: {instead})")
            keep = [i for i in range(len(names)) if usable[i] and i not in wheel_why]
            if keep:
                add("joint", f, keep)
        elif f == "velocity":
            wheels = [i for i in wheel_why if usable[i]]
            if wheels:
                add("wheel", f, wheels, "; ".join(dict.fromkeys(wheel_why[i] for i in wheels)))
            keep = [i for i in range(len(names)) if usable[i] and i not in wheel_why]
            if keep:
                add("velocity", f, keep)
        else:
            keep = [i for i in range(len(names)) if usable[i]]
            if keep:
                add("current" if "current" in c.topic.lower() else "effort", f, keep)
    return Decision(out, left)


def _decide_imu(c: Candidate, stats: dict[str, Stats], left: list[str]) -> Decision:
    if not stats:
        return Decision([], left)
    (s,) = stats.values()
    cols = {"angular_velocity": slice(0, 3), "linear_acceleration": slice(3, 6), "orientation": slice(6, 10)}
    filled = []
    for f, sl in cols.items():
        if not s.filled[sl].all():
            what = "not estimated in every recording" if f == "orientation" else "not filled in every recording"
            left.append(f"{f} ({what}: covariance[0] = -1 or all zeros)")
        elif not (s.hi[sl] > s.lo[sl]).any():
            left.append(f"{f} (constant over all recordings)")
        else:
            filled.append(f)
    base = camel(c.topic) or "Imu"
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
    if not outputs:
        return Decision([], left)
    detail = ", ".join(
        f + (" (as gravity and motion, split at 0.3 Hz)" if f == "linear_acceleration" else "") for f in filled
    )
    table = {"kind": "imu", "topic": c.topic, "outputs": outputs}
    return Decision([SensorDraft("imu", c.topic, table, detail, s.rate_hz)], left)


def _decide_fields(c: Candidate, stats: dict[str, Stats], left: list[str]) -> Decision:
    if not stats:
        return Decision([], left)
    (s,) = stats.values()
    usable = s.usable()
    keep = [i for i in range(len(c.names)) if usable[i]]
    for reason in ("not filled in every recording", "constant over all recordings"):
        gone = [c.names[i] for i in range(len(c.names)) if not usable[i] and s.why_not(i) == reason]
        if gone:
            left.append(f"{listed(gone)} ({reason})")
    if not keep:
        return Decision([], left)
    paths = [c.names[i] for i in keep]
    lo, hi = widen(s.lo[keep], s.hi[keep])
    base = type_base(c.type)
    role = FIELD_ROLES.get(base) or ("array" if base.endswith("MultiArray") else snake(c.topic) or "fields")
    stem = camel(c.topic)
    names = [stem + camel(p.removeprefix("data") if base.endswith("MultiArray") else p) for p in paths]
    table = {"kind": "fields", "topic": c.topic, "paths": paths, "names": names, "lo": lo, "hi": hi}
    detail = f"{len(paths)} field{'s' if len(paths) > 1 else ''}: {listed(paths)}"
    return Decision([SensorDraft(role, c.topic, table, detail, s.rate_hz)], left)


_DECIDE = {"joint_state": _decide_joints, "imu": _decide_imu, "fields": _decide_fields}
"""A candidate's kind -> what decides its sensors."""


def snake(text: str) -> str:
    """``/robot/limb/left`` -> ``robot_limb_left``."""
    return "_".join(p for p in re.split(r"[^A-Za-z0-9]+", text) if p).lower()


def name_sensors(drafts: list[SensorDraft]) -> list[SensorDraft]:
    """``drafts`` named and in profile order (joints, wheels, velocities, IMUs, efforts, then the
    rest by topic). A role on one topic names its sensor (``joint``); on several, each is named
    by what tells their topics apart (``arm_effort``, ``gripper_effort``), as are their prefixes."""
    by_role: dict[str, list[SensorDraft]] = {}
    for d in drafts:
        by_role.setdefault(d.role, []).append(d)
    used: set[str] = set()
    for role, group in by_role.items():
        parts = [d.topic.strip("/").split("/") for d in group]
        shared = set.intersection(*(set(p) for p in parts)) if len(group) > 1 else set()
        for d, segs in zip(group, parts):
            qual = snake("_".join(s for s in segs if s not in shared)) if len(group) > 1 else ""
            name = f"{qual}_{role}" if qual else role
            base, k = name, 2
            while name in used:
                name, k = f"{base}_{k}", k + 1
            used.add(name)
            d.name = name
            if d.table["kind"] == "joint_state":
                pre = ROLE_PREFIX[role]
                d.table = {"name": name, **d.table, "prefix": f"{qual}_{pre}" if qual else pre}
            else:
                d.table = {"name": name, **d.table}
    for d in drafts:  # keep the table's keys in the order the docs list them
        order = kind_keys(SENSOR_KINDS[d.table["kind"]])
        d.table = {k: d.table[k] for k in order if k in d.table}
    return sorted(drafts, key=lambda d: (ROLE_RANK.get(d.role, 5), d.topic))
