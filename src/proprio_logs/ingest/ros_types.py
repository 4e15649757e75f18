"""ROS message definitions held to what rosbags' generated code may contain, before it is built.

rosbags parses a definition (``.msg`` text, ROS 1 or ROS 2, or IDL) with a grammar, then builds
each type's dataclass and deserialiser as Python source from the parse tree and execs it. What
that source holds from the recording is the parse tree's names (which its grammar admits as
identifiers, mostly: ``MSG: 9lives/Header`` parses, and its class does not compile) and its
constants as ``repr`` literals. `check_types` holds a parse tree to that again: every name an
identifier, every constant a scalar, every referenced type a type name, defined where one schema
must define them all (a bag may name a type none of its definitions gives: rosbags fails only on
decoding it, and the rosbag2 project's own test bags do so). Both readers that register a
recording's definitions ask it first, the ROS 1 MCAP decoder (`proprio_logs.ingest.mcap`) and the
bag reader (`proprio_logs.ingest.bag`): a gap in rosbags' grammar is a `SchemaError`, never code.
"""

from __future__ import annotations

import re
from typing import Any

from rosbags.interfaces import Nodetype

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
"""A field, constant or base-type name as rosbags' generated code may hold it."""
TYPE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*(?:/[A-Za-z][A-Za-z0-9_]*)*")
"""A message type name (``pkg/Type``, ``pkg/msg/Type``)."""
_SCALARS = (bool, int, float, str)


class SchemaError(ValueError):
    """A message definition that cannot be decoded; its text is one short sentence."""


def parse_error(error: str, text: str, prefix: int) -> str:
    """rosbags' parse error (which quotes the whole definition) as the line it stopped at;
    ``prefix``: the characters rosbags put before ``text`` (positions count from there)."""
    parts = error.split("\n")
    pos = int(parts[2]) - prefix if len(parts) > 2 and parts[2].isdigit() else -1
    if not 0 <= pos <= len(text):
        return "rosbags cannot parse its definition"
    line = text[:pos].count("\n") + 1
    bad = text[pos:].split("\n", 1)[0]
    return f"rosbags cannot parse line {line} of its definition: {bad[:80]!r}"


def check_types(types: dict[str, Any], builtin: set[str] | None) -> None:
    """Every name of ``types`` (rosbags' parse tree, a ``Typesdict``) an identifier, every
    constant a scalar, every referenced type a type name in ``types`` or ``builtin`` (None: any
    type name); else `SchemaError`."""
    known = None if builtin is None else builtin | set(types)

    def field_type(desc: Any) -> None:
        kind, arg = desc
        if kind == Nodetype.BASE:  # (name, string bound)
            ok = _NAME.fullmatch(str(arg[0])) is not None and isinstance(arg[1], int)
        elif kind == Nodetype.NAME:
            if known is not None and arg not in known:
                raise SchemaError(f"it uses the type {str(arg)[:80]!r}, which it does not define")
            ok = TYPE_NAME.fullmatch(arg) is not None
        else:  # ARRAY, SEQUENCE: (element, size)
            field_type(arg[0])
            ok = isinstance(arg[1], int)
        if not ok:
            raise SchemaError(f"a field type {str(desc)[:80]} is not one rosbags' grammar makes")

    for typename, (consts, fields) in types.items():
        if not TYPE_NAME.fullmatch(typename):
            raise SchemaError(f"it defines a type named {typename[:80]!r}")
        for cname, ctype, value in consts:
            if not (_NAME.fullmatch(cname) and _NAME.fullmatch(ctype) and type(value) in _SCALARS):
                raise SchemaError(f"its constant {cname[:80]!r} of {typename} is not a name and a scalar")
        for fname, desc in fields:
            if not _NAME.fullmatch(fname):
                raise SchemaError(f"its field {fname[:80]!r} of {typename} is not a name")
            field_type(desc)
