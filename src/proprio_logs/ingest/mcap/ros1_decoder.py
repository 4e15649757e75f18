"""ROS 1 messages of MCAP files decoded by rosbags' type system: a recording never becomes code.

mcap_ros1's decoder (its vendored genpy) writes each ``ros1msg`` schema out as Python source and
imports it, so a constant's name in a recording ran as code, and a module it failed to import was
dumped to ``/tmp/foo`` (issue 26). rosbags parses the definition with a grammar and builds its
dataclass and deserialiser from the parse tree, in memory; what it compiles holds the schema's
names (which its grammar admits only as identifiers) and its constants as ``repr`` literals.
`proprio_logs.ingest.ros_types.check_types` holds the parse tree to that again before anything
is registered, so a gap in rosbags' grammar is a parse error here, not code.

One fresh `Typestore` per schema, never the global one: two schemas of one file may define a
dependency differently, and nothing registered outlives the reader.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.msg import normalize_msgtype

from proprio_logs.ingest.ros_types import TYPE_NAME, SchemaError, check_types, parse_error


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
    if not TYPE_NAME.fullmatch(name):
        raise SchemaError(f"its type name {name[:80]!r} is not a ROS type name")
    try:
        text = definition.decode()
    except UnicodeDecodeError as err:
        raise SchemaError(f"its definition is not UTF-8 text (byte {err.start})") from None
    try:
        types = get_types_from_msg(text, name)
    except TypesysError as err:
        raise SchemaError(parse_error(str(err), text, len(f"MSG: {name}\n"))) from None
    store = get_typestore(Stores.EMPTY)
    check_types(types, set(store.fielddefs))
    typename = normalize_msgtype(name)
    try:
        store.register(types)
        store.get_msgdef(typename)  # builds the deserialiser now: a failure is the schema's
    except (TypesysError, KeyError, SyntaxError, TypeError, ValueError) as err:
        raise SchemaError(f"rosbags cannot build its types ({type(err).__name__}: {err})") from None
    deserialize = store.deserialize_ros1
    return lambda data: deserialize(data, typename)
