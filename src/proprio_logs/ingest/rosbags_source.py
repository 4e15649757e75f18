"""rosbag1 files and sqlite3 rosbag2 bags (folders or lone ``.db3``) as a `Source`, via rosbags.

`AnyReader` opens the bag and builds the typestore (types from the bag's own definitions, or
ROS 2 Humble for bags that carry none). Messages are read from each storage file with that
file's own connections: rosbags' directory reader matches storage connections to the
``metadata.yaml`` ones by QoS too, and real bags whose two QoS strings differ (rosbag2's own
``talker`` test bag) then yield no message at all.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from proprio_logs.errors import RecordingError, UnsupportedFormatError
from proprio_logs.ingest.batch import RawBatch, batches_from_raw
from proprio_logs.ingest.source import Channel, RawTuple


def _open_anyreader(path: Path) -> Any:
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.typesys import Stores, get_typestore

    reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
    try:
        reader.open()
    except AnyReaderError as err:
        text = str(err)
        if "Serialization format" in text:
            raise UnsupportedFormatError(
                f"{path} stores its messages in an unknown serialisation ({text.split('format ')[-1].rstrip('.')}); "
                f"proprio-logs decodes rosbag2 bags serialised as cdr. Re-record with a standard rmw."
            ) from err
        raise RecordingError(f"{path} is not a readable ROS bag ({text.rstrip('.')}); is the file complete?") from err
    except (Reader1Error, Reader2Error, OSError, ValueError, KeyError) as err:
        raise RecordingError(f"{path} is not a readable ROS bag ({err}); is the file complete?") from err
    return reader


class RosbagsSource:
    """A rosbag1 ``.bag``, a rosbag2 folder with sqlite3 storage, or a lone ``.db3``."""

    def __init__(self, path: Path, *, format: str) -> None:
        self.path = path
        self.format = format
        self.warnings: list[str] = []
        self._reader = _open_anyreader(path)
        self._storages: list[tuple[Any, bool]] = []  # (storage reader, message-compressed)
        if format == "bag":
            self._storages = []
        else:
            inner = self._reader.readers[0].storage
            storages = getattr(inner, "storages", None)
            if storages is None:
                self._storages = [(inner, False)]
            else:
                compressed = getattr(getattr(inner, "metadata", None), "compression_mode", "") == "message"
                self._storages = [(s, compressed) for s in storages]
        self._channels: list[Channel] = []
        self._conn_channel: dict[int, Channel] = {}
        self._msgtype: dict[Any, str] = {}
        self._conns = self._reader.connections if format == "bag" else [c for s, _ in self._storages for c in s.connections]
        for conn in self._conns:
            ext = conn.ext
            encoding = "ros1" if format == "bag" else getattr(ext, "serialization_format", "cdr")
            ch = Channel(
                key=id(conn), topic=conn.topic, type=conn.msgtype, encoding=encoding,
                schema_encoding=str(getattr(conn.msgdef, "format", "")), schema=str(getattr(conn.msgdef, "data", "")).encode(),
            )
            self._conn_channel[id(conn)] = ch
            self._channels.append(ch)

    def channels(self) -> list[Channel]:
        return list(self._channels)

    def message_count(self, topics: set[str]) -> int | None:
        """From the bag's index (rosbag1 chunk info, rosbag2 metadata)."""
        try:
            return sum(int(c.msgcount) for c in self._conns if c.topic in topics)
        except (AttributeError, TypeError, ValueError):
            return None

    def raw(self, topics: set[str] | None = None, *, ordered: bool = True) -> Iterator[RawTuple]:
        try:
            if self.format == "bag":
                conns = [c for c in self._reader.connections if topics is None or c.topic in topics]
                if conns:
                    for conn, t, data in self._reader.messages(connections=conns):
                        yield self._conn_channel[id(conn)], int(t), int(t), 0, bytes(data)
                return
            iters = []
            for storage, compressed in self._storages:
                conns = [c for c in storage.connections if topics is None or c.topic in topics]
                if conns:
                    iters.append(self._storage_iter(storage, conns, compressed))
            if len(iters) == 1 or not ordered:
                for it in iters:
                    yield from it
            else:
                yield from heapq.merge(*iters, key=lambda r: r[1])
        except RecordingError:
            raise
        except Exception as err:
            raise RecordingError(f"{self.path} is corrupt: reading its messages failed ({err}).") from err

    def batches(self, topics: set[str] | None = None) -> Iterator[RawBatch]:
        """Messages in bag order, a few thousand per channel joined into one buffer each."""
        return batches_from_raw(self.raw(topics, ordered=False))

    def _storage_iter(self, storage: Any, conns: list[Any], compressed: bool) -> Iterator[RawTuple]:
        if compressed:
            import zstandard

        for conn, t, data in storage.messages(conns):
            raw = zstandard.decompress(data) if compressed else data
            yield self._conn_channel[id(conn)], int(t), int(t), 0, bytes(raw)

    def decoder(self, channel: Channel) -> Callable[[bytes], Any]:
        if channel.encoding not in ("cdr", "ros1"):
            raise UnsupportedFormatError(
                f"Topic {channel.topic} in {self.path} uses serialisation {channel.encoding!r}, which "
                f"proprio-logs cannot decode; supported: cdr and ros1."
            )
        store = self._reader.typestore
        typename = channel.type
        if typename not in store.fielddefs:
            raise UnsupportedFormatError(
                f"Topic {channel.topic} in {self.path} has type {typename}, whose definition is neither "
                f"in the bag nor in ROS 2 Humble; proprio-logs cannot decode it."
            )
        if channel.encoding == "ros1":
            return lambda data: store.deserialize_ros1(data, typename)
        return lambda data: store.deserialize_cdr(data, typename)

    def close(self) -> None:
        self._reader.close()
