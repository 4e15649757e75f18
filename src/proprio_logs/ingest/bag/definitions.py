"""rosbags' bag readers, with each bag's message definitions checked before rosbags builds them.

`AnyReader` registers every connection's definition in a typestore, which builds each type's
deserialiser as Python source and execs it: a definition its grammar admits but whose code does
not compile (``MSG: 9lives/Header``) was an unexpected ``SyntaxError``, and a gap in the grammar
would be code run. Here each sub-reader parses its connections' definitions as `AnyReader` will
and holds them to `proprio_logs.ingest.ros_types.check_types` as soon as it is open, before
`AnyReader` registers anything: a bad one is a `SchemaError` naming its topic. A definition
that does not parse is left to rosbags, which fails on it the same way before it builds anything.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag2 import Reader as Reader2
from rosbags.typesys import TypesysError, get_types_from_idl, get_types_from_msg

from proprio_logs.ingest.ros_types import SchemaError, check_types

_IDL_SEP = "=" * 80 + "\n"


def _types(conn: Any) -> dict[str, Any]:
    """A connection's definition parsed as `AnyReader` parses it."""
    data = conn.msgdef.data
    if conn.msgdef.format == MessageDefinitionFormat.MSG:
        return dict(get_types_from_msg(data, conn.msgtype))
    if not data.startswith(f"{_IDL_SEP}IDL: "):
        return dict(get_types_from_idl(data))
    types: dict[str, Any] = {}
    for part in data.split(_IDL_SEP)[1:]:
        types.update(get_types_from_idl(part.split("\n", 1)[1]))
    return types


def check_definitions(connections: Iterable[Any]) -> None:
    """`SchemaError` naming the connection whose definition gives a type that rosbags' generated
    code must not hold (see `check_types`). The types checked are the ones `AnyReader` registers:
    every definition's, a later one of a type replacing an earlier one. A type that is referenced
    and defined nowhere is allowed (rosbags fails on it only when a message of it is decoded)."""
    types: dict[str, Any] = {}
    origin: dict[str, Any] = {}
    try:
        for conn in connections:
            if conn.msgdef.format != MessageDefinitionFormat.NONE:
                parsed = _types(conn)
                types.update(parsed)
                origin.update(dict.fromkeys(parsed, conn))
    except (TypesysError, ValueError, IndexError):
        return  # rosbags' own parse of the same text fails, before it builds anything
    for name, desc in types.items():
        try:
            check_types({name: desc}, None)
        except SchemaError as err:
            conn = origin[name]
            raise SchemaError(
                f"the message definition of topic {conn.topic} ({str(conn.msgtype)[:80]}) cannot be parsed ({err})"
            ) from None


class _Checked:
    """A bag reader whose `open` checks its connections' definitions (closing it if they fail)."""

    connections: Any

    def open(self) -> None:
        super().open()  # type: ignore[misc]
        try:
            check_definitions(self.connections)
        except BaseException:
            self.close()  # type: ignore[attr-defined]
            raise


class _Reader1(_Checked, Reader1):
    pass


class _Reader2(_Checked, Reader2):
    pass


class CheckedAnyReader(AnyReader):
    """rosbags' `AnyReader` over sub-readers that check their definitions when opened, which
    `AnyReader.open` does before it registers them."""

    def __init__(self, paths: Sequence[Path], *, default_typestore: Any) -> None:
        super().__init__(paths, default_typestore=default_typestore)
        self.readers = [_Reader2(p) for p in paths] if self.is2 else [_Reader1(p) for p in paths]
