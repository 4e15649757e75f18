"""`RecordingWriter`: messages to a recording in any format proprio-logs reads, atomically.

The real writers do the writing: ``mcap`` and its support packages (MCAP with ROS 2 CDR, ROS 1,
JSON or protobuf), rosbags (rosbag1, rosbag2 with sqlite3 or mcap storage); the bytes are the
encoders' (`proprio_logs.writers.encoders`). The output's checks and its atomic move onto the
path are `proprio_logs._io`'s (`check_output`, `staged_output`), as for every other output.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable, Mapping
from io import BytesIO
from pathlib import Path
from types import TracebackType
from typing import Any, ClassVar

from mcap.writer import CompressionType, Writer
from mcap_protobuf.writer import Writer as ProtoWriter
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys import get_types_from_msg

from proprio_logs._io import check_output, output_errors, staged_output
from proprio_logs.errors import OutputError
from proprio_logs.writers.encoders import MessageEncoder, ProtobufTypes
from proprio_logs.writers.types import MessageTypes, ros1_name, typestore

_ENCODINGS: dict[str, str | None] = {
    "mcap-ros2": "cdr",
    "mcap-ros1": "ros1",
    "mcap-json": "json",
    "mcap-protobuf": None,
    "bag": "ros1",
    "rosbag2": "cdr",
    "rosbag2-mcap": "cdr",
}
"""Each format the writer writes, with the message encoding of its bytes (protobuf builds
messages, not bytes)."""

FORMATS = tuple(_ENCODINGS)


class _Dropped(Exception):
    """Unwinds the staged output without committing it (`RecordingWriter.abort`)."""


class RecordingWriter:
    """Write messages to a recording, atomically (`proprio_logs._io.staged_output`: built beside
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
        if format not in FORMATS:
            raise OutputError(f"Unknown recording format {format!r}; expected one of {', '.join(FORMATS)}.")
        self.path = Path(path)
        self.format = format
        check_output(self.path, inputs=[Path(p) for p in inputs], force=force, folder=format.startswith("rosbag2"))
        ts = typestore(format in ("mcap-ros1", "bag"))
        for name, text in (types or {}).items():
            ts.register(get_types_from_msg(text, name))
        self._types = MessageTypes(ts)
        encoding = _ENCODINGS[format]
        self._encoder = None if encoding is None else MessageEncoder(encoding, types=self._types, nan_as_null=False)
        self._proto = ProtobufTypes(self._types) if format == "mcap-protobuf" else None
        self._channels: dict[str, tuple[str, Any]] = {}
        self._schemas: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self._file: Any = None
        self._closed = False
        write: dict[str, Callable[[str, str, dict, int, int, int], None]] = {
            "mcap-ros2": self._write_mcap,
            "mcap-json": self._write_mcap,
            "mcap-ros1": self._write_mcap_ros1,
            "mcap-protobuf": self._write_mcap_protobuf,
        }
        self._write_one = write.get(format, self._write_rosbags)
        stack = contextlib.ExitStack()
        self._target = stack.enter_context(staged_output(self.path, kind="rosbag2"))
        with stack:  # a writer that cannot open drops the staged output
            self._writer = self._open(chunk_size, compression)
            self._stack = stack.pop_all()

    # ---------------------------------------------------------------- lifecycle
    def _open(self, chunk_size: int, compression: str) -> Any:
        if self.format.startswith("mcap-"):
            self._file = open(self._target, "wb")  # noqa: SIM115 (closed in _finish_writer)
            opts: dict[str, Any] = {"chunk_size": chunk_size, "compression": CompressionType[compression.upper()]}
            if self.format == "mcap-ros1":
                # here only: every command loads this module, and one that reads must not load
                # mcap_ros1 (its decoders hand schemas to genpy; tests/ingest/test_hostile_schemas.py)
                from mcap_ros1.writer import Writer as Ros1Writer

                return Ros1Writer(self._file, **opts)
            if self.format == "mcap-protobuf":
                return ProtoWriter(self._file, **opts)
            mcap = Writer(self._file, **opts)
            mcap.start(profile="ros2" if self.format == "mcap-ros2" else "", library="proprio-logs")
            return mcap
        bag: Bag1Writer | Bag2Writer
        if self.format == "bag":
            bag = Bag1Writer(self._target)
        else:
            plugin = StoragePlugin.MCAP if self.format == "rosbag2-mcap" else StoragePlugin.SQLITE3
            bag = Bag2Writer(self._target, version=9, storage_plugin=plugin)
        bag.open()
        return bag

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
        try:
            if self.format.startswith("mcap-"):
                self._writer.finish()
            else:
                self._writer.close()
        finally:
            if self._file is not None:
                self._file.close()

    def close(self) -> None:
        """Finish the file (index, summary, footer) and move it onto ``path``."""
        if self._closed:
            return
        self._closed = True
        with self._stack:
            self._finish_writer()

    def abort(self) -> None:
        """Drop everything written; ``path`` is left as it was."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(Exception):  # the writer's files released; what it wrote is dropped anyway
            self._finish_writer()
        self._stack.__exit__(_Dropped, _Dropped(), None)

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
        with output_errors(self.path, self._target.parent):
            self._write_one(topic, msgtype, norm, t_ns, log_ns, seq)

    def _write_mcap(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        """mcap-ros2 and mcap-json: our schemas and channels, the encoder's bytes."""
        assert self._encoder is not None
        if topic not in self._channels:
            if msgtype not in self._schemas:
                name, encoding, data = self._encoder.schema(msgtype)
                self._schemas[msgtype] = self._writer.register_schema(name=name, encoding=encoding, data=data)
            cid = self._writer.register_channel(
                topic=topic, message_encoding=self._encoder.encoding, schema_id=self._schemas[msgtype]
            )
            self._channels[topic] = (msgtype, cid)
        data = self._encoder.serialise(msgtype, norm)
        self._writer.add_message(
            channel_id=self._channels[topic][1], log_time=log_ns, publish_time=t_ns, sequence=seq, data=data
        )

    def _write_mcap_ros1(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        assert self._encoder is not None
        self._channels.setdefault(topic, (msgtype, None))
        cls = self._ros1_class(msgtype)
        self._writer.write_message(
            topic, cls(self._encoder.serialise(msgtype, norm)), log_time=log_ns, publish_time=t_ns, sequence=seq
        )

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
                ros1_name(msgtype).replace("/", "_"),
                (),
                {"_type": ros1_name(msgtype), "_full_text": text, "__init__": __init__, "serialize": serialize},
            )
            self._ros1_classes[key] = cls
        return cls

    def _write_mcap_protobuf(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        assert self._proto is not None
        self._channels.setdefault(topic, (msgtype, None))
        self._writer.write_message(
            topic, self._proto.build(msgtype, norm), log_time=log_ns, publish_time=t_ns, sequence=seq
        )

    def _write_rosbags(self, topic: str, msgtype: str, norm: dict, t_ns: int, log_ns: int, seq: int) -> None:
        """bag, rosbag2 and rosbag2-mcap: rosbags' connections, the encoder's bytes."""
        assert self._encoder is not None
        if topic not in self._channels:
            conn = self._writer.add_connection(topic, msgtype, typestore=self._types.ts)
            self._channels[topic] = (msgtype, conn)
        self._writer.write(self._channels[topic][1], log_ns, self._encoder.serialise(msgtype, norm))
