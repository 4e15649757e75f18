"""A labelled copy of a ROS bag: every message of a rosbag1 ``.bag`` or rosbag2 bag (folder or
lone ``.db3``) plus the activity channels (see `activity_channels`), as MCAP or as a bag of the
input's own format.

rosbags reads the input and writes bag outputs, so connections keep their type, definition,
hash and ROS 1 caller id / latching or ROS 2 serialisation and QoS, and message bytes are copied
as read. The MCAP output has the input's encoding: profile ``ros1`` with ``ros1msg`` schemas for
a ``.bag``, profile ``ros2`` with ``ros2msg``/``ros2idl`` schemas and the QoS in the channel
metadata (as rosbag2's own MCAP storage does) for a rosbag2 bag. The output is built in a
folder beside the target and renamed onto it (`proprio_logs._io.staged_output`; a rosbag2
folder carries our marker, and ``force`` replaces only such a folder); the input is never
modified.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from mcap.writer import Writer

from proprio_logs._io import check_output, is_rosbag2, staged_output
from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.export.activity_channels import TOPICS, EncodedChannel, activity_channels
from proprio_logs.export.mcap_annotate import merged
from proprio_logs.ingest.bag.reader import open_bag_reader
from proprio_logs.ingest.formats import sniff
from proprio_logs.types import Deviation, Predictions

__all__ = ["copy_bag_with_predictions", "is_rosbag1", "is_rosbag2_input"]


def is_rosbag1(path: Path) -> bool:
    """A ROS 1 bag file (by its magic, not its name: `proprio_logs.ingest.formats.sniff`)."""
    return sniff(path) == "bag"


def is_rosbag2_input(path: Path) -> bool:
    """A rosbag2 bag rosbags' reader copies: a rosbag2 folder (`is_rosbag2`) or a lone ``.db3``."""
    path = Path(path)
    return is_rosbag2(path) or (path.is_file() and path.suffix == ".db3")


def _ros2_definition(conn: Any, default: Any) -> tuple[str, str, str]:
    """``(schema encoding, definition, RIHS01 hash)`` of a rosbag2 connection; a bag that carries
    no definition (sqlite3 bags before Iron) takes ROS 2 Humble's, as reading it does."""
    from rosbags.interfaces import MessageDefinitionFormat

    fmt = conn.msgdef.format
    if fmt != MessageDefinitionFormat.NONE and conn.msgdef.data:
        return ("ros2idl" if fmt == MessageDefinitionFormat.IDL else "ros2msg"), conn.msgdef.data, conn.digest
    if conn.msgtype not in default.fielddefs:
        raise OutputError(
            f"Topic {conn.topic} has type {conn.msgtype}, whose definition is neither in the bag nor in "
            "ROS 2 Humble, so no copy can describe it; write .parquet or .csv instead."
        )
    return "ros2msg", default.generate_msgdef(conn.msgtype, ros_version=2)[0], default.hash_rihs01(conn.msgtype)


class _McapSink:
    """Writes the copy as MCAP: profile and schemas of the input's ROS version."""

    def __init__(self, path: Path, ros1: bool, default: Any) -> None:
        self._file = open(path, "wb")  # noqa: SIM115 (closed in close())
        self._writer = Writer(self._file)
        self._writer.start(profile="ros1" if ros1 else "ros2", library="proprio-logs")
        self._ros1, self._default = ros1, default
        self._schemas: dict[tuple[str, str, bytes], int] = {}

    def _schema(self, name: str, encoding: str, data: str | bytes) -> int:
        raw = data.encode() if isinstance(data, str) else data
        key = (name, encoding, raw)
        if key not in self._schemas:
            self._schemas[key] = self._writer.register_schema(name, encoding, raw)
        return self._schemas[key]

    def copy_connection(self, conn: Any) -> int:
        if self._ros1:
            sid = self._schema(conn.msgtype.replace("/msg/", "/"), "ros1msg", conn.msgdef.data)
            meta = {}
            if conn.ext.callerid:
                meta["callerid"] = str(conn.ext.callerid)
            if conn.ext.latching is not None:
                meta["latching"] = "true" if conn.ext.latching else "false"
            return self._writer.register_channel(conn.topic, "ros1", sid, meta)
        from rosbags.rosbag2.metadata import dump_qos_v8

        encoding, text, _ = _ros2_definition(conn, self._default)
        sid = self._schema(conn.msgtype, encoding, text)
        meta = {"offered_qos_profiles": dump_qos_v8(list(conn.ext.offered_qos_profiles))}
        return self._writer.register_channel(conn.topic, conn.ext.serialization_format, sid, meta)

    def add_channel(self, ch: EncodedChannel, typestore: Any) -> int:
        sid = self._schema(ch.schema_name, ch.schema_encoding, ch.schema)
        return self._writer.register_channel(ch.topic, ch.message_encoding, sid, ch.metadata)

    def write(self, key: int, t_ns: int, data: bytes) -> None:
        self._writer.add_message(key, t_ns, data, t_ns)

    def close(self) -> None:
        self._writer.finish()
        self._file.close()

    def abort(self) -> None:
        self._file.close()


class _BagSink:
    """Writes the copy with rosbags' writer of the input's own format."""

    def __init__(self, path: Path, ros1: bool, src: Path, default: Any) -> None:
        if ros1:
            from rosbags.rosbag1 import Writer as Writer1

            self._writer: Any = Writer1(path)
        else:
            from rosbags.rosbag2 import StoragePlugin
            from rosbags.rosbag2 import Writer as Writer2

            mcap = src.is_dir() and any(f.suffix == ".mcap" for f in src.iterdir())
            self._writer = Writer2(
                path, version=9, storage_plugin=StoragePlugin.MCAP if mcap else StoragePlugin.SQLITE3
            )
        self._writer.open()
        self._ros1, self._default = ros1, default
        self._conns: list[Any] = []

    def _add(self, conn: Any) -> int:
        self._conns.append(conn)
        return len(self._conns) - 1

    def copy_connection(self, conn: Any) -> int:
        if self._ros1:
            return self._add(
                self._writer.add_connection(
                    conn.topic,
                    conn.msgtype,
                    msgdef=conn.msgdef.data,
                    md5sum=conn.digest,
                    callerid=conn.ext.callerid,
                    latching=conn.ext.latching,
                )
            )
        _, text, digest = _ros2_definition(conn, self._default)
        return self._add(
            self._writer.add_connection(
                conn.topic,
                conn.msgtype,
                msgdef=text,
                rihs01=digest,
                serialization_format=conn.ext.serialization_format,
                offered_qos_profiles=list(conn.ext.offered_qos_profiles),
            )
        )

    def add_channel(self, ch: EncodedChannel, typestore: Any) -> int:
        return self._add(self._writer.add_connection(ch.topic, ch.msgtype, typestore=typestore))

    def write(self, key: int, t_ns: int, data: bytes) -> None:
        self._writer.write(self._conns[key], t_ns, data)

    def close(self) -> None:
        self._writer.close()

    def abort(self) -> None:
        with contextlib.suppress(Exception):
            self._writer.close()


def copy_bag_with_predictions(
    src: Path,
    dst: Path,
    predictions: Predictions,
    deviations: Sequence[Deviation] | None = None,
    *,
    as_mcap: bool,
    force: bool = False,
) -> Path:
    """Copy bag ``src`` to ``dst`` with the activity channels added; returns ``dst``.

    ``as_mcap``: write MCAP (ROS 1 or ROS 2 profile, as the input); else a bag of the input's
    format (``.bag`` for a ``.bag``, a rosbag2 folder of the input's storage for rosbag2).

    Raises:
        OutputError: ``dst`` is ``src``, exists without ``force`` or is no output of ours to
            replace (`proprio_logs._io.check_output`), or its folder is missing or cannot be
            written; a type has no definition to copy.
        RecordingError: ``src`` is no readable bag, or its messages cannot all be read.
    """
    from rosbags.typesys import Stores, get_typestore

    src, dst = Path(src), Path(dst)
    ros1 = is_rosbag1(src)
    if not ros1 and not is_rosbag2_input(src):
        raise RecordingError(f"{src} is no ROS bag (a .bag file, a rosbag2 folder or a .db3 file).")
    check_output(dst, inputs=[src], force=force, folder=not (as_mcap or ros1))
    default = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    added = activity_channels(predictions, deviations, encoding="ros1" if ros1 else "cdr")
    reader = open_bag_reader(src, ros1=ros1)
    try:
        with staged_output(dst, kind="rosbag2") as target:
            sink: Any = _McapSink(target, ros1, default) if as_mcap else _BagSink(target, ros1, src, default)
            try:
                _copy(reader, sink, added, default)
            except BaseException:
                sink.abort()
                raise
            sink.close()
    finally:
        reader.close()
    return dst


def _copy(reader: Any, sink: Any, added: list[EncodedChannel], typestore: Any) -> None:
    keys = {}
    for conn in reader.connections:
        if conn.topic not in TOPICS:
            keys[conn.id] = sink.copy_connection(conn)
    added_keys = [sink.add_channel(ch, typestore) for ch in added]
    pending = merged(added)
    nxt = next(pending, None)
    expected = sum(int(c.msgcount) for c in reader.connections if c.id in keys)
    copied = 0
    for conn, t, data in _read(reader.messages(connections=[c for c in reader.connections if c.id in keys])):
        while nxt is not None and nxt[0] <= t:
            sink.write(added_keys[nxt[1]], nxt[0], nxt[2])
            nxt = next(pending, None)
        sink.write(keys[conn.id], int(t), bytes(data))
        copied += 1
    while nxt is not None:
        sink.write(added_keys[nxt[1]], nxt[0], nxt[2])
        nxt = next(pending, None)
    if copied != expected:
        raise RecordingError(
            f"Only {copied} of the bag's {expected} indexed messages could be read, so no complete copy can "
            "be made; write .parquet or .csv instead."
        )


def _read(messages: Iterable[Any]) -> Iterator[Any]:
    """The input's messages; its reader's failure is a `RecordingError` (a failure to write the
    copy is not: it is the output's, see `proprio_logs._io.output_errors`)."""
    it = iter(messages)
    while True:
        try:
            item = next(it)
        except StopIteration:
            return
        except (OSError, ValueError, KeyError) as err:
            raise RecordingError(f"Reading the bag's messages failed ({err}); is the file complete?") from err
        yield item
