"""Schemas and message bytes per encoding: ROS 2 CDR, ROS 1, JSON, and protobuf messages.

Serialisation is the rosbags typestores' (ROS 2 Humble, ROS 1 Noetic) and protobuf's own,
never hand-written. `MessageEncoder` serves `RecordingWriter` (on the writer's own types, with
its custom ones) and the writers that copy a recording's records and add a few channels.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from proprio_logs.errors import OutputError
from proprio_logs.writers.types import MessageTypes, ros1_name, to_builtin, typestore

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


def json_schema(types: MessageTypes, msgtype: str, *, nullable_floats: bool = False) -> dict[str, Any]:
    """The JSON Schema of ``msgtype`` (``nullable_floats``: a float field may be null, NaN's spelling)."""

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
    """Schemas and message bytes for one MCAP message encoding.

    ``cdr`` (ROS 2: ``ros2msg`` schemas, ``std_msgs/msg/String`` names), ``ros1`` (``ros1msg``,
    ``std_msgs/String``) or ``json`` (``jsonschema``). ``msgtype`` is given in ROS 2 form,
    ``msg`` as for `RecordingWriter.write`. ``types``: the types to use (default: the encoding's
    typestore, fresh). ``nan_as_null`` (JSON): NaN written as null and float fields schema'd to
    accept null, as the annotated copies write; False writes Python's ``NaN``, as
    `RecordingWriter` always has.
    """

    SCHEMA_ENCODINGS: ClassVar[dict[str, str]] = {"cdr": "ros2msg", "ros1": "ros1msg", "json": "jsonschema"}

    def __init__(self, encoding: str, *, types: MessageTypes | None = None, nan_as_null: bool = True) -> None:
        if encoding not in self.SCHEMA_ENCODINGS:
            raise OutputError(
                f"Unknown message encoding {encoding!r}; expected one of {', '.join(self.SCHEMA_ENCODINGS)}."
            )
        self.encoding = encoding
        self.types = types if types is not None else MessageTypes(typestore(encoding == "ros1"))
        self.nan_as_null = nan_as_null

    @property
    def typestore(self) -> Any:
        """The rosbags typestore that defines the types (for the rosbags writers' connections)."""
        return self.types.ts

    def schema(self, msgtype: str) -> tuple[str, str, bytes]:
        """``(schema name, schema encoding, schema data)`` of ``msgtype`` in this encoding."""
        if self.encoding == "json":
            text = json.dumps(json_schema(self.types, msgtype, nullable_floats=self.nan_as_null))
            return msgtype, "jsonschema", text.encode()
        if self.encoding == "ros1":
            return ros1_name(msgtype), "ros1msg", self.types.msgdef(msgtype, 1).encode()
        return msgtype, "ros2msg", self.types.msgdef(msgtype, 2).encode()

    def encode(self, msgtype: str, msg: Mapping[str, Any]) -> bytes:
        """One message's bytes; `OutputError` for an unknown type or field."""
        return self.serialise(msgtype, self.types.normalise(msgtype, msg, msgtype))

    def serialise(self, msgtype: str, norm: Mapping[str, Any]) -> bytes:
        """The bytes of a message already normalised (`MessageTypes.normalise`)."""
        if self.encoding == "json":
            plain = to_builtin(norm)
            if self.nan_as_null:
                plain = _json_safe(plain)
            return json.dumps(plain, separators=(",", ":"), allow_nan=not self.nan_as_null).encode()
        obj = self.types.build(msgtype, norm)
        if self.encoding == "ros1":
            return bytes(self.types.ts.serialize_ros1(obj, msgtype))
        return bytes(self.types.ts.serialize_cdr(obj, msgtype))


class ProtobufTypes:
    """Protobuf message classes built at run time from ROS field definitions (one file per type)."""

    def __init__(self, types: MessageTypes) -> None:
        self.types = types
        self.pool = descriptor_pool.DescriptorPool()
        self.classes: dict[str, Any] = {}

    @staticmethod
    def full_name(msgtype: str) -> str:
        return msgtype.replace("/", ".")

    def message_class(self, msgtype: str) -> Any:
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
        """A protobuf message of ``msgtype`` from a normalised dict."""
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
