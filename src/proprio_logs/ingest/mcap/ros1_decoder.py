"""ROS 1 messages of MCAP files decoded by rosbags' type system: a recording never becomes code.

mcap_ros1's decoder (its vendored genpy) writes each ``ros1msg`` schema out as Python source and
imports it, so a constant's name in a recording ran as code, and a module it failed to import was
dumped to ``/tmp/foo`` (issue 26). rosbags parses the definition with a grammar and builds its
dataclass and deserialiser from the parse tree, in memory; what it compiles holds the schema's
names (which its grammar admits only as identifiers) and its constants as ``repr`` literals.
`_check` holds the parse tree to that again before anything is registered, so a gap in rosbags'
grammar is a parse error here, not code.

One fresh `Typestore` per schema, never the global one: two schemas of one file may define a
dependency differently, and nothing registered outlives the reader.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.msg import normalize_msgtype

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
"""A field, constant or base-type name as rosbags' generated code may hold it."""
_TYPE = re.compile(r"[A-Za-z][A-Za-z0-9_]*(?:/[A-Za-z][A-Za-z0-9_]*)*")
"""A message type name (``pkg/Type``, ``pkg/msg/Type``)."""
_SCALARS = (bool, int, float, str)


class SchemaError(ValueError):
    """A ``ros1msg`` schema that cannot be decoded; its text is one short sentence."""


class Ros1Decoders:
    """The ``decoder_for`` of mcap's decoder factories for ``ros1`` / ``ros1msg`` channels,
    one decoder per schema id (a factory serves one file, whose ids are unique)."""

    def __init__(self) -> None:
        self._decoders: dict[int, Callable[[bytes], Any]] = {}

    def decoder_for(self, message_encoding: str, schema: Any) -> Callable[[bytes], Any] | None:
        if message_encoding != "ros1" or schema is None or schema.encoding != "ros1msg":
            return None
        dec = self._decoders.get(schema.id)
        if dec is None:
            dec = self._decoders[schema.id] = ros1_decoder(schema.name, bytes(schema.data))
        return dec


def ros1_decoder(name: str, definition: bytes) -> Callable[[bytes], Any]:
    """A function from ROS 1 message bytes to a rosbags dataclass of type ``name``, whose
    concatenated definition (``MSG: pkg/Type`` sections between ``===`` lines) is ``definition``."""
    if not _TYPE.fullmatch(name):
        raise SchemaError(f"its type name {name[:80]!r} is not a ROS type name")
    try:
        text = definition.decode()
    except UnicodeDecodeError as err:
        raise SchemaError(f"its definition is not UTF-8 text (byte {err.start})") from None
    try:
        types = get_types_from_msg(text, name)
    except TypesysError as err:
        raise SchemaError(_where(str(err), text, len(f"MSG: {name}\n"))) from None
    store = get_typestore(Stores.EMPTY)
    _check(types, set(store.fielddefs))
    typename = normalize_msgtype(name)
    try:
        store.register(types)
        store.get_msgdef(typename)  # builds the deserialiser now: a failure is the schema's
    except (TypesysError, KeyError, SyntaxError, TypeError, ValueError) as err:
        raise SchemaError(f"rosbags cannot build its types ({type(err).__name__}: {err})") from None
    deserialize = store.deserialize_ros1
    return lambda data: deserialize(data, typename)


def _where(error: str, text: str, prefix: int) -> str:
    """rosbags' parse error (which quotes the whole definition) as the line it stopped at."""
    parts = error.split("\n")
    pos = int(parts[2]) - prefix if len(parts) > 2 and parts[2].isdigit() else -1
    if not 0 <= pos <= len(text):
        return "rosbags cannot parse its definition"
    line = text[:pos].count("\n") + 1
    bad = text[pos:].split("\n", 1)[0]
    return f"rosbags cannot parse line {line} of its definition: {bad[:80]!r}"


def _check(types: dict[str, Any], builtin: set[str]) -> None:
    """Every name an identifier, every constant a scalar, every referenced type defined."""
    known = builtin | set(types)

    def field_type(desc: Any) -> None:
        kind, arg = desc
        if kind == Nodetype.BASE:  # (name, string bound)
            ok = _NAME.fullmatch(str(arg[0])) is not None and isinstance(arg[1], int)
        elif kind == Nodetype.NAME:
            if arg not in known:
                raise SchemaError(f"it uses the type {str(arg)[:80]!r}, which it does not define")
            ok = _TYPE.fullmatch(arg) is not None
        else:  # ARRAY, SEQUENCE: (element, size)
            field_type(arg[0])
            ok = isinstance(arg[1], int)
        if not ok:
            raise SchemaError(f"a field type {str(desc)[:80]} is not one rosbags' grammar makes")

    for typename, (consts, fields) in types.items():
        if not _TYPE.fullmatch(typename):
            raise SchemaError(f"it defines a type named {typename[:80]!r}")
        for cname, ctype, value in consts:
            if not (_NAME.fullmatch(cname) and _NAME.fullmatch(ctype) and type(value) in _SCALARS):
                raise SchemaError(f"its constant {cname[:80]!r} of {typename} is not a name and a scalar")
        for fname, desc in fields:
            if not _NAME.fullmatch(fname):
                raise SchemaError(f"its field {fname[:80]!r} of {typename} is not a name")
            field_type(desc)
