"""Collect one sensor's readings into a columnar `Stream`.

A collector receives its readings a batch at a time (`extend`): header stamps, log and
publish times and value rows as arrays, filled by `columnar.ChannelReader` either by copying
fields by layout or, message by message, through the collector's own ``row`` (the library
path); `plan` tells the reader which fields make a row, `build` turns copied columns into rows
with the same rules as ``row``. `finish` then chooses the times (header by default, falling
back to log time for messages without a header), sorts, and de-duplicates them (first reading
of a timestamp kept), counting both in warnings. Memory is that of the sensor's own arrays.

A sensor's kind names its collector by key (`proprio_logs.profiles.kinds.Sensor.collector`);
`COLLECTORS` holds them: ``paths`` (any numeric fields), ``joint_state``, ``imu``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from proprio_logs.errors import TopicError
from proprio_logs.ingest.columnar import Plan
from proprio_logs.ingest.fields import get, getter, stamp_ns
from proprio_logs.profiles.kinds import Registry, Sensor
from proprio_logs.profiles.sensors import IMU_FIELDS, ImuSensor, JointStateSensor
from proprio_logs.types import Stream, TimeSource


def _floats(cols: list[np.ndarray]) -> np.ndarray:
    return np.column_stack(cols).astype(np.float64, copy=False)


class Collector:
    """Base: times and rows for one topic; subclasses turn a message into a float64 row."""

    def __init__(self, name: str, topic: str, fields: tuple[str, ...], where: str) -> None:
        self.name, self.topic, self.fields, self.where = name, topic, fields, where
        self.type = ""
        self._parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self.count = 0
        self.headerless = 0
        self.warnings: list[str] = []

    def extend(
        self,
        msgtype: str,
        stamp: np.ndarray,
        header: np.ndarray,
        log_ns: np.ndarray,
        pub_ns: np.ndarray,
        rows: np.ndarray,
    ) -> None:
        """Append a batch: ``stamp`` is the header stamp where ``header``, else the log time."""
        if not self.type:
            self.type = msgtype
        self._keep(stamp, log_ns, pub_ns, rows)
        self.count += len(stamp)
        self.headerless += len(header) - int(np.count_nonzero(header))

    def _keep(self, stamp: np.ndarray, log_ns: np.ndarray, pub_ns: np.ndarray, rows: np.ndarray) -> None:
        self._parts.append((stamp, log_ns, pub_ns, rows))

    def row(self, msg: Any) -> Any:
        raise NotImplementedError

    def plan(self, msg: Any) -> Plan | None:
        """The fields that make ``msg``'s row, for the columnar path (None: decode such messages)."""
        return None

    def _column(self, k: int, dtype: type) -> np.ndarray:
        if not self._parts:
            return np.zeros((0, len(self.fields)) if k == 3 else 0, dtype=dtype)
        return np.concatenate([p[k] for p in self._parts]).astype(dtype, copy=False)

    def times(self, source: TimeSource) -> np.ndarray:
        k = {TimeSource.log: 1, TimeSource.publish: 2}.get(source, 0)
        return self._column(k, np.int64)

    def values(self) -> np.ndarray:
        return self._column(3, np.float64).reshape(self.count, len(self.fields))

    def finish(self, source: TimeSource) -> tuple[Stream, list[str]]:
        pre: list[str] = []
        times = self.times(source)
        if source is TimeSource.header and self.count and self.headerless == 0 and not times.any():
            pre.append(f"{self.name} ({self.topic}): every header stamp is zero (never set); log time was used.")
            source = TimeSource.log
            times = self.times(source)
        t, values, warnings = sort_dedupe(times, self.values(), f"{self.name} ({self.topic})")
        self._parts = []
        warnings = pre + warnings
        if source is TimeSource.header and self.headerless and self.headerless < self.count:
            warnings.append(
                f"{self.name} ({self.topic}): {self.headerless} of {self.count} messages have no header; "
                f"their log time was used."
            )
        stream = Stream(
            name=self.name, topic=self.topic, source_type=self.type, t_ns=t, values=values, fields=self.fields
        )
        return stream, self.warnings + warnings


COLLECTORS: Registry[Callable[[Any, str], Collector]] = Registry("collector")
"""Key (a sensor kind's `Sensor.collector`) -> what makes the collector of such a sensor, called
as ``factory(sensor, where)`` (``where`` names the sensor in messages): a `Collector` class."""


def sort_dedupe(t: np.ndarray, values: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Sort by ``t`` (stable) and keep the first reading of each timestamp; warn about both."""
    warnings: list[str] = []
    if len(t) > 1:
        back = int(np.count_nonzero(np.diff(t) < 0))
        if back:
            order = np.argsort(t, kind="stable")
            t, values = t[order], values[order]
            warnings.append(f"{what}: {back} out-of-order timestamps; readings were sorted by time.")
        keep = np.ones(len(t), dtype=bool)
        keep[1:] = np.diff(t) != 0
        dups = len(t) - int(np.count_nonzero(keep))
        if dups:
            t, values = t[keep], values[keep]
            warnings.append(f"{what}: {dups} duplicate timestamps; the first reading of each was kept.")
    return t, values, warnings


class JointStateCollector(Collector):
    """``sensor_msgs/JointState``: one field (position/velocity/effort) by joint name.

    The name -> index lookup is cached per distinct name list (name order may change between
    messages). With the profile's ``index`` mapping, indices are used instead of names. A
    message whose field array is empty gives a NaN row (counted in a warning).
    """

    def __init__(self, sensor: JointStateSensor, where: str) -> None:
        super().__init__(sensor.name, sensor.topic, sensor.raw_fields, where)
        self.sensor = sensor
        self._lookup: dict[tuple[str, ...], np.ndarray] = {}
        self._fixed = np.asarray(sensor.index, dtype=np.intp) if sensor.index is not None else None
        self._nan = np.full(len(sensor.names), np.nan)
        self.empty = 0

    def _index(self, names: tuple[str, ...]) -> np.ndarray:
        idx = self._lookup.get(names)
        if idx is None:
            if not names:
                raise TopicError(
                    f"JointState messages on {self.topic} carry no joint names, so {self.where} cannot "
                    f"match its joints; add index = [...] (one array index per name) to that sensor."
                )
            pos = {n: i for i, n in enumerate(names)}
            missing = [n for n in self.sensor.names if n not in pos]
            if missing:
                raise TopicError(
                    f"JointState on {self.topic} lacks joint(s) {missing} that {self.where} needs; the "
                    f"message names {list(names)}. Fix the profile's names or give it an index mapping."
                )
            idx = np.asarray([pos[n] for n in self.sensor.names], dtype=np.intp)
            self._lookup[names] = idx
        return idx

    def row(self, msg: Any) -> Any:
        try:
            raw = get(msg, self.sensor.field)
            names = get(msg, "name") if self._fixed is None else None
        except AttributeError:
            raise TopicError(
                f"Messages on {self.topic} have no {self.sensor.field!r}/'name' fields, so they are no "
                f"JointState; {self.where} expects sensor_msgs/JointState there."
            ) from None
        values = np.asarray(raw, dtype=np.float64)
        if len(values) == 0:
            self.empty += 1
            return self._nan
        idx = self._fixed if self._fixed is not None else self._index(tuple(names or ()))
        if self._fixed is not None and int(idx.max()) >= len(values):
            raise TopicError(
                f"JointState on {self.topic} has {len(values)} {self.sensor.field!r} values but the index "
                f"mapping of {self.where} reads index {int(idx.max())}; fix its index list."
            )
        if self._fixed is None and len(values) < len(names or ()):
            out = np.full(len(idx), np.nan)
            ok = idx < len(values)
            out[ok] = values[idx[ok]]
            self.empty += 1
            return out
        return values[idx]

    def plan(self, msg: Any) -> Plan | None:
        field = self.sensor.field
        try:
            n = len(get(msg, field))
            names = tuple(get(msg, "name")) if self._fixed is None else None
        except (AttributeError, TypeError):
            return None
        if n == 0:
            return None
        if names is not None:
            if n < len(names):
                return None
            try:
                idx = self._index(names)
            except TopicError:
                return None  # the per-message path raises it, with the message's names
        else:
            assert self._fixed is not None
            idx = self._fixed
            if int(idx.max()) >= n:
                return None
        getters = tuple((lambda m, k=int(k): get(m, field)[k]) for k in idx)
        fixed = self._fixed is not None

        def key(m: Any) -> Any:
            return len(get(m, field)), None if fixed else tuple(get(m, "name"))

        return Plan(getters, key, _floats)

    def finish(self, source: TimeSource) -> tuple[Stream, list[str]]:
        if self.empty:
            self.warnings.append(
                f"{self.name} ({self.topic}): {self.empty} messages lacked {self.sensor.field!r} values "
                f"for some joints; those readings are NaN."
            )
        return super().finish(source)


COLLECTORS.add("joint_state", JointStateCollector)


class PathCollector(Collector):
    """Numeric fields by path (``angular_velocity.x``, ``motor.current[3]``, ``data[0]``): the
    sensor's `Sensor.raw_fields`."""

    def __init__(self, sensor: Sensor, where: str) -> None:
        super().__init__(sensor.name, sensor.topic, sensor.raw_fields, where)
        try:
            self._getters: list[Callable[[Any], Any]] = [getter(p) for p in self.fields]
        except ValueError as err:
            raise TopicError(
                f"Field path {err.args[0]!r} of {where} is malformed; write e.g. 'motor.current[3]'."
            ) from None

    def row(self, msg: Any) -> Any:
        out = []
        for path, g in zip(self.fields, self._getters):
            try:
                out.append(float(g(msg)))
            except (AttributeError, IndexError, KeyError, TypeError) as err:
                raise TopicError(
                    f"Messages on {self.topic} ({self.type or 'unknown type'}) have no numeric field "
                    f"{path!r}, which {self.where} reads ({type(err).__name__}: {err})."
                ) from None
        return out

    def plan(self, msg: Any) -> Plan | None:
        try:
            for g in self._getters:
                float(g(msg))
        except (AttributeError, IndexError, KeyError, TypeError, ValueError):
            return None
        return Plan(tuple(self._getters), _no_key, _floats)


COLLECTORS.add("paths", PathCollector)


def _no_key(msg: Any) -> None:
    return None


class ImuCollector(PathCollector):
    """``sensor_msgs/Imu`` components, with the message's own "no estimate" markers honoured.

    The message definition (and REP 145) says a driver without an estimate for a part sets
    element 0 of that part's covariance to -1; many IMUs without a filter publish orientation so,
    often as an all-zero quaternion. Those values are NaN here, not zeros a model would trust,
    and a warning counts them.
    """

    def __init__(self, sensor: ImuSensor, where: str) -> None:
        super().__init__(sensor, where)
        cols = {f: [k for k, c in enumerate(self.fields) if c.startswith(f + ".")] for f in IMU_FIELDS}
        self._cols = {f: c for f, c in cols.items() if c}
        self._cov = {f: getter(f"{f}_covariance[0]") for f in self._cols}
        self.missing = dict.fromkeys(self._cols, 0)

    def row(self, msg: Any) -> Any:
        out = super().row(msg)
        for f, cols in self._cols.items():
            try:
                none = float(self._cov[f](msg)) == -1.0
            except (AttributeError, IndexError, KeyError, TypeError, ValueError):
                none = False  # encodings without covariances (JSON, protobuf) say nothing
            if not none and f == "orientation":
                none = all(out[k] == 0.0 for k in cols)  # not a rotation: no estimate either
            if none:
                self.missing[f] += 1
                for k in cols:
                    out[k] = math.nan
        return out

    def plan(self, msg: Any) -> Plan | None:
        base = super().plan(msg)
        if base is None:
            return None
        parts = []
        for f in self._cols:
            try:
                float(self._cov[f](msg))
                parts.append(f)
            except (AttributeError, IndexError, KeyError, TypeError, ValueError):
                pass  # as in `row`: no covariance, no marker
        k = len(self.fields)

        def build(cols: list[np.ndarray]) -> np.ndarray:
            out = _floats(cols[:k])
            covs = dict(zip(parts, cols[k:]))
            for f, c in self._cols.items():
                none = covs[f].astype(np.float64) == -1.0 if f in covs else np.zeros(len(out), dtype=bool)
                if f == "orientation":
                    none |= (out[:, c] == 0.0).all(axis=1)
                if none.any():
                    self.missing[f] += int(np.count_nonzero(none))
                    out[np.ix_(none, np.asarray(c, dtype=np.intp))] = math.nan
            return out

        return Plan(base.getters + tuple(self._cov[f] for f in parts), _no_key, build)

    def finish(self, source: TimeSource) -> tuple[Stream, list[str]]:
        stream, warnings = super().finish(source)
        n = self.count
        for f, k in self.missing.items():
            if k:
                warnings.append(
                    f"{self.name} ({self.topic}): {k} of {n} readings give no {f} ({f}_covariance[0] = -1"
                    f"{' or an all-zero quaternion' if f == 'orientation' else ''}: the driver has no estimate); "
                    f"those values are NaN, so steps that need them stay unknown. A profile whose IMU outputs leave "
                    f"{f} out, and a model trained on it, label them."
                )
        return stream, warnings


COLLECTORS.add("imu", ImuCollector)


def collector_for(sensor: Sensor, profile_name: str) -> Collector:
    """The collector its kind names (`Sensor.collector`, a key of `COLLECTORS`)."""
    return COLLECTORS[sensor.collector](sensor, f"sensor {sensor.name!r} of profile {profile_name!r}")


class StampCollector(Collector):
    """Only the header stamps of a topic (for `info`): its row is empty, so the columnar path
    copies just ``header.stamp`` and no field is decoded per message."""

    def __init__(self, topic: str) -> None:
        super().__init__(topic, topic, (), f"the header stamps of {topic}")
        self.stamps: list[np.ndarray] = []

    def _keep(self, stamp: np.ndarray, log_ns: np.ndarray, pub_ns: np.ndarray, rows: np.ndarray) -> None:
        """Keep the stamps alone (the header stamp, else the log time): 8 bytes a message."""
        self.stamps.append(np.asarray(stamp, dtype=np.int64))

    def row(self, msg: Any) -> Any:
        return ()

    def plan(self, msg: Any) -> Plan | None:
        return Plan((), _no_key, _no_columns)


def _no_columns(cols: list[np.ndarray]) -> np.ndarray:
    return np.zeros((1, 0), dtype=np.float64)  # broadcasts to the (n, 0) rows of any batch


class LabelCollector:
    """A string field (``data``, or a JSON path) as a step function of time."""

    def __init__(self, topic: str, field: str) -> None:
        self.topic, self.field = topic, field
        try:
            self._get = getter(field)
        except ValueError:
            raise TopicError(
                f"Annotation field path {field!r} is malformed; write e.g. 'data' or 'activity.name'."
            ) from None
        self.t_header: list[int] = []
        self.t_log: list[int] = []
        self.t_pub: list[int] = []
        self.labels: list[str] = []

    def add(self, msg: Any, log_ns: int, pub_ns: int, msgtype: str) -> None:
        try:
            value = self._get(msg)
        except (AttributeError, IndexError, KeyError, TypeError):
            raise TopicError(
                f"Messages on {self.topic} ({msgtype}) have no field {self.field!r} to read labels from; "
                f"annotations are std_msgs/String 'data' or a JSON channel's field path."
            ) from None
        stamp = stamp_ns(msg)
        self.t_header.append(log_ns if stamp is None else stamp)
        self.t_log.append(log_ns)
        self.t_pub.append(pub_ns)
        self.labels.append(str(value))
