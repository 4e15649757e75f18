"""Write ROS-typed messages to every recording format proprio-logs reads.

One front door, `RecordingWriter`, over the real writers: MCAP (ROS 2 CDR, ROS 1, JSON,
protobuf) through ``mcap`` and its support packages, rosbag1 and rosbag2 (sqlite3 or mcap
storage) through rosbags. Messages are given as nested dicts with ROS 2 field names; the
rosbags typestores (ROS 2 Humble, ROS 1 Noetic) define the types and do the serialisation.
Used by the simulator, the tests' round trips and the annotated-MCAP export.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Mapping
from io import BytesIO
from pathlib import Path
from types import TracebackType
from typing import Any, ClassVar

import numpy as np

from proprio_logs._io import StagedOutput, check_output, output_errors
from proprio_logs.errors import OutputError

__all__ = ["FORMATS", "MessageEncoder", "RecordingWriter", "to_builtin"]

FORMATS = ("mcap-ros2", "mcap-ros1", "mcap-json", "mcap-protobuf", "bag", "rosbag2", "rosbag2-mcap")

_DTYPES: dict[str, Any] = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "octet": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
_PROTO_TYPES = {
    "bool": "TYPE_BOOL",
    "byte": "TYPE_UINT32",
    "char": "TYPE_UINT32",
    "octet": "TYPE_UINT32",
    "int8": "TYPE_INT32",
    "uint8": "TYPE_UINT32",
    "int16": "TYPE_INT32",
    "uint16": "TYPE_UINT32",
    "int32": "TYPE_INT32",
    "uint32": "TYPE_UINT32",
    "int64": "TYPE_INT64",
    "uint64": "TYPE_UINT64",
    "float32": "TYPE_FLOAT",
    "float64": "TYPE_DOUBLE",
    "string": "TYPE_STRING",
    "wstring": "TYPE_STRING",
}
_JSON_TYPES = {"bool": "boolean", "string": "string", "wstring": "string", "float32": "number", "float64": "number"}


def _typestore(ros1: bool) -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)


def _ros1_name(msgtype: str) -> str:
    """``sensor_msgs/msg/JointState`` -> ``sensor_msgs/JointState`` (the ROS 1 spelling)."""
    return msgtype.replace("/msg/", "/")


def to_builtin(value: Any) -> Any:
    """A decoded message (rosbags dataclass, numpy arrays) as plain dicts, lists and numbers."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [to_builtin(v) for v in value]
    if isinstance(value, Mapping):
        return {k: to_builtin(v) for k, v in value.items()}
    if hasattr(value, "__dataclass_fields__"):
        return {k: to_builtin(getattr(value, k)) for k in value.__dataclass_fields__ if k != "__msgtype__"}
    return value


class _Types:
    """Turns nested dicts into typed values using one rosbags typestore's field definitions."""

    def __init__(self, typestore: Any) -> None:
        self.ts = typestore
        self._msgdefs: dict[tuple[str, int], str] = {}

    def fields(self, msgtype: str) -> list[tuple[str, Any]]:
        if msgtype not in self.ts.fielddefs:
            raise OutputError(
                f"Message type {msgtype!r} is unknown to the rosbags typestore; give its .msg "
                f"definition in RecordingWriter(types={{...}})."
            )
        return list(self.ts.fielddefs[msgtype][1])

    def default(self, desc: Any) -> Any:
        kind, sub = desc
        if kind == 1:
            name = sub[0]
            return "" if name in ("string", "wstring") else (False if name == "bool" else 0)
        if kind == 2:
            return {}
        if kind == 3:
            (ikind, isub), length = sub
            if ikind == 1 and isub[0] in _DTYPES:
                return np.zeros(length, dtype=_DTYPES[isub[0]])
            return [self.default((ikind, isub)) for _ in range(length)]
        if kind == 4:
            (ikind, isub), _ = sub
            if ikind == 1 and isub[0] in _DTYPES:
                return np.zeros(0, dtype=_DTYPES[isub[0]])
            return []
        raise OutputError(f"Unsupported field kind {kind!r}.")

    def normalise(self, msgtype: str, msg: Mapping[str, Any], where: str) -> dict[str, Any]:
        """Every field present (defaults filled), sequences of numbers as typed numpy arrays."""
        if not isinstance(msg, Mapping):
            raise OutputError(f"{where}: expected a dict for a {msgtype}, got {type(msg).__name__}.")
        fields = self.fields(msgtype)
        known = {n for n, _ in fields}
        extra = set(msg) - known
        if extra:
            raise OutputError(f"{where}: {msgtype} has no field(s) {sorted(extra)}; its fields are {sorted(known)}.")
        out: dict[str, Any] = {}
        for name, desc in fields:
            out[name] = self._value(desc, msg[name], f"{where}.{name}") if name in msg else self._filled(desc)
        return out

    def _filled(self, desc: Any) -> Any:
        kind, sub = desc
        if kind == 2:
            return self.normalise(sub, {}, sub)
        if kind == 3 and sub[0][0] == 2:
            return [self.normalise(sub[0][1], {}, sub[0][1]) for _ in range(sub[1])]
        return self.default(desc)

    def _value(self, desc: Any, value: Any, where: str) -> Any:
        kind, sub = desc
        if kind == 1:
            return value
        if kind == 2:
            return self.normalise(sub, value, where)
        (ikind, isub), length = sub
        if ikind == 1 and isub[0] in _DTYPES:
            arr = np.asarray(value, dtype=_DTYPES[isub[0]]).reshape(-1)
            if kind == 3 and len(arr) != length:
                raise OutputError(f"{where}: expected {length} values, got {len(arr)}.")
            return arr
        items = list(value)
        if kind == 3 and len(items) != length:
            raise OutputError(f"{where}: expected {length} values, got {len(items)}.")
        if ikind == 2:
            return [self.normalise(isub, v, f"{where}[{i}]") for i, v in enumerate(items)]
        return [str(v) for v in items]

    def build(self, msgtype: str, norm: Mapping[str, Any]) -> Any:
        """A rosbags message object from a normalised dict (for CDR and ROS 1 serialisation)."""
        cls = self.ts.types[msgtype]
        kwargs: dict[str, Any] = {}
        for name, (kind, sub) in self.fields(msgtype):
            v = norm[name]
            if kind == 2:
                v = self.build(sub, v)
            elif kind in (3, 4) and sub[0][0] == 2:
                v = [self.build(sub[0][1], x) for x in v]
            kwargs[name] = v
        return cls(**kwargs)

    def msgdef(self, msgtype: str, ros_version: int) -> str:
        key = (msgtype, ros_version)
        text = self._msgdefs.get(key)
        if text is None:
            text = self._msgdefs[key] = str(self.ts.generate_msgdef(msgtype, ros_version=ros_version)[0])
        return text

    def dependencies(self, msgtype: str) -> list[str]:
        """``msgtype`` and every message type it uses, dependencies first."""
        order: list[str] = []

        def visit(t: str) -> None:
            if t in order:
                return
            for _, (kind, sub) in self.fields(t):
                if kind == 2:
                    visit(sub)
                elif kind in (3, 4) and sub[0][0] == 2:
                    visit(sub[0][1])
            order.append(t)

        visit(msgtype)
        return order


def _json_schema(types: _Types, msgtype: str, *, nullable_floats: bool = False) -> dict[str, Any]:
    def of(desc: Any) -> dict[str, Any]:
        kind, sub = desc
        if kind == 1:
            if nullable_floats and sub[0] in ("float32", "float64"):
                return {"type": ["number", "null"]}
            return {"type": _JSON_TYPES.get(sub[0], "integer")}
        if kind == 2:
            return obj(sub)
        item = of(sub[0])
        arr: dict[str, Any] = {"type": "array", "items": item}
        if kind == 3:
            arr["minItems"] = arr["maxItems"] = sub[1]
        return arr

    def obj(t: str) -> dict[str, Any]:
        return {
            "title": t,
            "type": "object",
            "properties": {name: of(desc) for name, desc in types.fields(t)},
        }

    return obj(msgtype)


def _json_safe(value: Any) -> Any:
    """Plain values with NaN as None: JSON has no NaN, and a null reads back as missing."""
    if isinstance(value, float):
        return None if value != value else value
    if isinstance(value, list):
        return [_json_safe(v) for v in value]
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    return value


class MessageEncoder:
    """Schemas and message bytes for one MCAP message encoding, as `RecordingWriter` makes them.

    For writers that copy a recording's own records and add a few channels (the annotated
    copies): ``cdr`` (ROS 2: ``ros2msg`` schemas, ``std_msgs/msg/String`` names), ``ros1``
    (``ros1msg``, ``std_msgs/String``) or ``json`` (``jsonschema``; NaN written as null, so
    float fields accept null). Serialisation is the rosbags typestores' (ROS 2 Humble, ROS 1
    Noetic), never hand-written. ``msgtype`` is given in ROS 2 form, ``msg`` as for
    `RecordingWriter.write`.
    """

    SCHEMA_ENCODINGS: ClassVar[dict[str, str]] = {"cdr": "ros2msg", "ros1": "ros1msg", "json": "jsonschema"}

    def __init__(self, encoding: str) -> None:
        if encoding not in self.SCHEMA_ENCODINGS:
            raise OutputError(
                f"Unknown message encoding {encoding!r}; expected one of {', '.join(self.SCHEMA_ENCODINGS)}."
            )
        self.encoding = encoding
        self._types = _Types(_typestore(encoding == "ros1"))

    @property
    def typestore(self) -> Any:
        """The rosbags typestore that defines the types (for the rosbags writers' connections)."""
        return self._types.ts

    def schema(self, msgtype: str) -> tuple[str, str, bytes]:
        """``(schema name, schema encoding, schema data)`` of ``msgtype`` in this encoding."""
        if self.encoding == "json":
            text = json.dumps(_json_schema(self._types, msgtype, nullable_floats=True))
            return msgtype, "jsonschema", text.encode()
        if self.encoding == "ros1":
            return _ros1_name(msgtype), "ros1msg", self._types.msgdef(msgtype, 1).encode()
        return msgtype, "ros2msg", self._types.msgdef(msgtype, 2).encode()

    def encode(self, msgtype: str, msg: Mapping[str, Any]) -> bytes:
        """One message's bytes; `OutputError` for an unknown type or field."""
        norm = self._types.normalise(msgtype, msg, msgtype)
        if self.encoding == "json":
            return json.dumps(_json_safe(to_builtin(norm)), separators=(",", ":"), allow_nan=False).encode()
        obj = self._types.build(msgtype, norm)
        if self.encoding == "ros1":
            return bytes(self._types.ts.serialize_ros1(obj, msgtype))
        return bytes(self._types.ts.serialize_cdr(obj, msgtype))


class _ProtoTypes:
    """Protobuf message classes built at run time from ROS field definitions (one file per type)."""

    def __init__(self, types: _Types) -> None:
        from google.protobuf import descriptor_pool

        self.types = types
        self.pool = descriptor_pool.DescriptorPool()
        self.classes: dict[str, Any] = {}

    @staticmethod
    def full_name(msgtype: str) -> str:
        return msgtype.replace("/", ".")

    def message_class(self, msgtype: str) -> Any:
        from google.protobuf import descriptor_pb2, message_factory

        if msgtype in self.classes:
            return self.classes[msgtype]
        for t in self.types.dependencies(msgtype):
            if t in self.classes:
                continue
            pkg, _, name = self.full_name(t).rpartition(".")
            fdp = descriptor_pb2.FileDescriptorProto(name=f"{t}.proto", package=pkg, syntax="proto3")
            deps: set[str] = set()
            mdp = fdp.message_type.add(name=name)
            for number, (fname, (kind, sub)) in enumerate(self.types.fields(t), start=1):
                f = mdp.field.add(name=fname, number=number)
                inner = (kind, sub) if kind in (1, 2) else sub[0]
                f.label = (
                    descriptor_pb2.FieldDescriptorProto.LABEL_REPEATED
                    if kind in (3, 4)
                    else descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL
                )
                if inner[0] == 2:
                    f.type = descriptor_pb2.FieldDescriptorProto.TYPE_MESSAGE
                    f.type_name = "." + self.full_name(inner[1])
                    deps.add(f"{inner[1]}.proto")
                else:
                    f.type = getattr(descriptor_pb2.FieldDescriptorProto, _PROTO_TYPES[inner[1][0]])
            fdp.dependency.extend(sorted(deps))
            self.pool.Add(fdp)
            self.classes[t] = message_factory.GetMessageClass(self.pool.FindMessageTypeByName(self.full_name(t)))
        return self.classes[msgtype]

    def build(self, msgtype: str, norm: Mapping[str, Any]) -> Any:
        msg = self.message_class(msgtype)()
        self._fill(msg, msgtype, norm)
        return msg

    def _fill(self, msg: Any, msgtype: str, norm: Mapping[str, Any]) -> None:
        for name, (kind, sub) in self.types.fields(msgtype):
            v = norm[name]
            if kind == 1:
                setattr(msg, name, v.item() if isinstance(v, np.generic) else v)
            elif kind == 2:
                self._fill(getattr(msg, name), sub, v)
            elif sub[0][0] == 2:
                for item in v:
                    self._fill(getattr(msg, name).add(), sub[0][1], item)
            else:
                getattr(msg, name).extend(v.tolist() if isinstance(v, np.ndarray) else v)


class RecordingWriter:
    """Write messages to a recording, atomically (`proprio_logs._io.StagedOutput`: built beside
    ``path``, moved onto it on close; a rosbag2 folder carries our marker).

    Args:
        path: output file (``.mcap``, ``.bag``) or folder (rosbag2 formats).
        format: one of `FORMATS`; ``"mcap-ros2"`` (CDR) by default.
        types: extra message definitions, msgtype -> ``.msg`` text, for custom types.
        inputs: files this output must never replace (`OutputError` if ``path`` is one).
        force: replace an existing ``path`` (default True: writers are called by code that has
            already checked its outputs with `proprio_logs._io.check_output`); only ever a file,
            or a folder this writer made (`proprio_logs._io.check_ours`), never another folder.
        chunk_size: MCAP chunk size in bytes (MCAP formats only).
        compression: MCAP chunk compression, ``"zstd"`` (default), ``"lz4"`` or ``"none"``.

    ``write(topic, msgtype, t_ns, msg, *, log_time_ns=None)``: ``msgtype`` in ROS 2 form
    (``"sensor_msgs/msg/JointState"``), ``msg`` a nested dict with ROS 2 field names (lists or
    numpy arrays for sequences; missing fields take their defaults). ``t_ns`` (int64 ns) is the
    reading time: it fills ``header.stamp`` when the message has a header without one, and is
    the publish time; ``log_time_ns`` defaults to ``t_ns``. On an exception inside the ``with``
    block nothing is left at ``path``. The machine's refusal to write (permission, full disk)
    is an `OutputError` naming ``path``.
    """

    _ros1_classes: ClassVar[dict[str, type]] = {}

    def __init__(
        self,
        path: Path | str,
        *,
        format: str = "mcap-ros2",
        types: Mapping[str, str] | None = None,
        inputs: Iterable[Path | str] = (),
        force: bool = True,
        chunk_size: int = 1024 * 1024,
        compression: str = "zstd",
    ) -> None:
        if compression not in ("zstd", "lz4", "none"):
            raise OutputError(f"Unknown MCAP compression {compression!r}; expected 'zstd', 'lz4' or 'none'.")
        self._chunk_size, self._compression = chunk_size, compression
        if format not in FORMATS:
            raise OutputError(f"Unknown recording format {format!r}; expected one of {', '.join(FORMATS)}.")
        self.path = Path(path)
        self.format = format
        check_output(self.path, inputs=[Path(p) for p in inputs], force=force, folder=format.startswith("rosbag2"))
        ros1 = format in ("mcap-ros1", "bag")
        ts = _typestore(ros1)
        if types:
            from rosbags.typesys import get_types_from_msg

            for name, text in types.items():
                ts.register(get_types_from_msg(text, name))
        self._types = _Types(ts)
        self._proto = _ProtoTypes(self._types) if format == "mcap-protobuf" else None
        self._staged = StagedOutput(self.path, kind="rosbag2")
        self._target = self._staged.path
        self._channels: dict[str, tuple[str, Any]] = {}
        self._schemas: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self._writer: Any = None
        self._file: Any = None
        self._closed = False
        with output_errors(self.path, self._staged.stage):
            self._open()

    # ---------------------------------------------------------------- lifecycle
    def _open(self) -> None:
        try:
            if self.format.startswith("mcap-"):
                from mcap.writer import CompressionType, Writer

                self._file = open(self._target, "wb")  # noqa: SIM115 (closed in close())
                opts: dict[str, Any] = {
                    "chunk_size": self._chunk_size,
                    "compression": CompressionType[self._compression.upper()],
                }
                if self.format == "mcap-ros1":
                    from mcap_ros1.writer import Writer as Ros1Writer

                    self._writer = Ros1Writer(self._file, **opts)
                elif self.format == "mcap-protobuf":
                    from mcap_protobuf.writer import Writer as ProtoWriter

                    self._writer = ProtoWriter(self._file, **opts)
                else:
                    self._writer = Writer(self._file, **opts)
                    self._writer.start(profile="ros2" if self.format == "mcap-ros2" else "", library="proprio-logs")
            elif self.format == "bag":
                from rosbags.rosbag1 import Writer as Bag1Writer

                self._writer = Bag1Writer(self._target)
                self._writer.open()
            else:
                from rosbags.rosbag2 import StoragePlugin
                from rosbags.rosbag2 import Writer as Bag2Writer

                plugin = StoragePlugin.MCAP if self.format == "rosbag2-mcap" else StoragePlugin.SQLITE3
                self._writer = Bag2Writer(self._target, version=9, storage_plugin=plugin)
                self._writer.open()
        except BaseException:
            self._staged.discard()
            raise

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def _finish_writer(self) -> None:
        if self.format.startswith("mcap-"):
            self._writer.finish()
            self._file.close()
        else:
            self._writer.close()

    def close(self) -> None:
        """Finish the file (index, summary, footer) and move it onto ``path``."""
        if self._closed:
            return
        self._closed = True
        try:
            with output_errors(self.path, self._staged.stage):
                self._finish_writer()
        except BaseException:
            self._drop()
            raise
        self._staged.commit()

    def abort(self) -> None:
        """Drop everything written; ``path`` is left as it was."""
        if self._closed:
            return
        self._closed = True
        try:
            self._finish_writer()
        except Exception:  # noqa: BLE001 (the partial output is discarded anyway)
            pass
        finally:
            self._drop()

    def _drop(self) -> None:
        if self._file is not None and not self._file.closed:
            with contextlib.suppress(OSError):  # a full disk fails the last flush too
                self._file.close()
        self._staged.discard()

    # ---------------------------------------------------------------- writing
    def write(
        self,
        topic: str,
        msgtype: str,
        t_ns: int,
        msg: Mapping[str, Any],
        *,
        log_time_ns: int | None = None,
    ) -> None:
        """Write one message (see the class docstring)."""
        if self._closed:
            raise OutputError(f"RecordingWriter for {self.path} is closed.")
        if "/msg/" not in msgtype and msgtype.count("/") == 1:
            msgtype = msgtype.replace("/", "/msg/")  # accept the ROS 1 spelling too
        t_ns = int(t_ns)
        log_ns = t_ns if log_time_ns is None else int(log_time_ns)
        known = self._channels.get(topic)
        if known is not None and known[0] != msgtype:
            raise OutputError(f"Topic {topic!r} was written as {known[0]}, cannot write a {msgtype} on it.")
        msg = dict(msg)
        field_names = [n for n, _ in self._types.fields(msgtype)]
        if "header" in field_names:
            header = dict(msg.get("header") or {})
            header.setdefault("stamp", {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000})
            msg["header"] = header
        norm = self._types.normalise(msgtype, msg, f"{topic} ({msgtype})")
        seq = self._sequence.get(topic, 0)
        self._sequence[topic] = seq + 1
        with output_errors(self.path, self._staged.stage):
            getattr(self, "_write_" + self.format.replace("-", "_"))(topic, msgtype, norm, t_ns, log_ns, seq)

    def _write_mcap_ros2(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        if topic not in self._channels:
            if msgtype not in self._schemas:
                self._schemas[msgtype] = self._writer.register_schema(
                    name=msgtype, encoding="ros2msg", data=self._types.msgdef(msgtype, 2).encode()
                )
            cid = self._writer.register_channel(topic=topic, message_encoding="cdr", schema_id=self._schemas[msgtype])
            self._channels[topic] = (msgtype, cid)
        data = self._types.ts.serialize_cdr(self._types.build(msgtype, norm), msgtype)
        self._writer.add_message(
            channel_id=self._channels[topic][1], log_time=log_ns, publish_time=t_ns, sequence=seq, data=bytes(data)
        )

    def _write_mcap_json(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        if topic not in self._channels:
            if msgtype not in self._schemas:
                schema = json.dumps(_json_schema(self._types, msgtype)).encode()
                self._schemas[msgtype] = self._writer.register_schema(name=msgtype, encoding="jsonschema", data=schema)
            cid = self._writer.register_channel(topic=topic, message_encoding="json", schema_id=self._schemas[msgtype])
            self._channels[topic] = (msgtype, cid)
        data = json.dumps(to_builtin(norm), separators=(",", ":")).encode()
        self._writer.add_message(
            channel_id=self._channels[topic][1], log_time=log_ns, publish_time=t_ns, sequence=seq, data=data
        )

    def _write_mcap_ros1(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        self._channels.setdefault(topic, (msgtype, None))
        data = bytes(self._types.ts.serialize_ros1(self._types.build(msgtype, norm), msgtype))
        cls = self._ros1_class(msgtype)
        self._writer.write_message(topic, cls(data), log_time=log_ns, publish_time=t_ns, sequence=seq)

    def _ros1_class(self, msgtype: str) -> type:
        """A genpy-like class for mcap_ros1's writer: ``_type``, ``_full_text``, ``serialize``."""
        text = self._types.msgdef(msgtype, 1)
        key = msgtype + "\0" + text
        cls = self._ros1_classes.get(key)
        if cls is None:

            def __init__(self: Any, data: bytes) -> None:
                self._data = data

            def serialize(self: Any, buff: BytesIO) -> None:
                buff.write(self._data)

            cls = type(
                _ros1_name(msgtype).replace("/", "_"),
                (),
                {"_type": _ros1_name(msgtype), "_full_text": text, "__init__": __init__, "serialize": serialize},
            )
            self._ros1_classes[key] = cls
        return cls

    def _write_mcap_protobuf(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        assert self._proto is not None
        self._channels.setdefault(topic, (msgtype, None))
        self._writer.write_message(
            topic, self._proto.build(msgtype, norm), log_time=log_ns, publish_time=t_ns, sequence=seq
        )

    def _write_bag(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        if topic not in self._channels:
            conn = self._writer.add_connection(topic, msgtype, typestore=self._types.ts)
            self._channels[topic] = (msgtype, conn)
        data = self._types.ts.serialize_ros1(self._types.build(msgtype, norm), msgtype)
        self._writer.write(self._channels[topic][1], log_ns, data)

    def _write_rosbag2(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        if topic not in self._channels:
            conn = self._writer.add_connection(topic, msgtype, typestore=self._types.ts)
            self._channels[topic] = (msgtype, conn)
        data = self._types.ts.serialize_cdr(self._types.build(msgtype, norm), msgtype)
        self._writer.write(self._channels[topic][1], log_ns, data)

    _write_rosbag2_mcap = _write_rosbag2
