"""A recording that is still being written (a robot still recording), read as it grows.

Like ``tail -f``: mcap's own `StreamReader` parses the file's records through a file object
whose reads wait for bytes that are not there yet, on a helper thread; the caller gets what
has arrived, a batch per channel, whenever the file pauses. It ends when the writer closes the
file (its Footer), when the file has not grown for ``idle_s`` seconds, or when ``stop`` is set
(Ctrl-C). Only MCAP can be read this way: bags are indexed at close, so a growing one is not
readable yet. Chunked files arrive a chunk at a time (as the writer flushes them); where
following ends inside a chunk (a writer that died, a file cut short), that chunk's complete
messages are kept, as a plain read of the cut file keeps them. A corrupt chunk is skipped with
the warning a plain read gives.
"""

from __future__ import annotations

import queue
import struct
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel as McapChannel
from mcap.records import Footer, Message, Schema
from mcap.stream_reader import StreamReader

from proprio_logs.errors import RecordingError, UnsupportedFormatError
from proprio_logs.ingest.batch import RawBatch, batch_of
from proprio_logs.ingest.mcap.chunks import CHUNK, ChunkSkipper, cut_chunk
from proprio_logs.ingest.mcap.source import MAGIC, decoder_factories, decoder_for
from proprio_logs.ingest.source import Channel, RawTuple, Source

POLL_S = 0.2
"""How long a read waits before looking at the file again."""

_END = object()


@dataclass(frozen=True)
class Follow:
    """How to follow a growing recording: end after ``idle_s`` seconds without growth (None:
    only when its writer closes it, or on Ctrl-C)."""

    idle_s: float | None = None


class _Growing:
    """A binary file whose ``read(n)`` waits (polling) until ``n`` bytes exist or following ends."""

    def __init__(self, fh: BinaryIO, stop: threading.Event, idle_s: float | None, poll_s: float) -> None:
        self._fh, self._stop, self._idle_s, self._poll_s = fh, stop, idle_s, poll_s
        self.waiting = threading.Event()
        self.ended = False  # a read came back short: following stopped (idle or stop)

    def read(self, n: int = -1) -> bytes:
        out = self._fh.read(n)
        if n < 0:
            return out
        since = time.monotonic()
        while len(out) < n and not self._stop.is_set():
            self.waiting.set()
            time.sleep(self._poll_s)
            more = self._fh.read(n - len(out))
            if more:
                out += more
                since = time.monotonic()
            elif self._idle_s is not None and time.monotonic() - since > self._idle_s:
                break
        self.waiting.clear()
        self.ended = len(out) < n
        return out


class FollowSource(Source):
    """A `Source` over a growing MCAP: `batches` blocks for new messages until the end."""

    format = "mcap"

    def __init__(self, path: Path, *, idle_s: float | None = None, poll_s: float = POLL_S) -> None:
        self.path = Path(path)
        self.name = str(self.path)
        self.warnings: list[str] = []
        self._fh = self.path.open("rb")
        head = self._fh.read(len(MAGIC))
        if head != MAGIC[: len(head)] or (len(head) == len(MAGIC) and head != MAGIC):
            self._fh.close()
            raise UnsupportedFormatError(
                f"{self.path} is no MCAP file; --follow reads a growing MCAP (bags are only readable once closed)."
            )
        self._fh.seek(0)
        self.stop = threading.Event()
        self._file = _Growing(self._fh, self.stop, idle_s, poll_s)
        self._queue: queue.Queue[Any] = queue.Queue(maxsize=4096)
        self._schemas: dict[int, Any] = {}
        self._channels: dict[int, Channel] = {}
        self._mcap_channels: dict[int, Any] = {}
        self._decoders: dict[int, Callable[[bytes], Any]] = {}
        self._factories: list[Any] | None = None
        self.error: BaseException | None = None
        self.finished = False
        self._thread = threading.Thread(target=self._read, name="mcap-follow", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        reader = StreamReader(self._file, skip_magic=False, emit_chunks=True)  # type: ignore[arg-type]
        good_end = len(MAGIC)
        chunks = ChunkSkipper(self.path, self.warnings)
        try:
            for rec in reader.records:
                start, good_end = good_end, reader._stream.count  # noqa: SLF001 (absolute offset after the record)
                for r in chunks.open(rec, start):
                    self._queue.put(r)
                if isinstance(rec, Footer):
                    self.finished = True
        except (EndOfFile, struct.error, McapError, ValueError, OSError) as err:
            if not self._file.ended:
                self.error = err  # a short read the file did not cause: damage
            else:  # following stopped inside a record: a chunk's complete messages are kept
                self._cut(good_end)
        finally:
            chunks.close()
            self._queue.put(_END)

    def _cut(self, at: int) -> None:
        """The complete records of the chunk at byte ``at``, where the file stops inside it."""
        self._fh.seek(at)
        head = self._fh.read(9)
        if len(head) == 9 and head[0] == CHUNK:
            for r in cut_chunk(self._fh.read())[0]:
                self._queue.put(r)

    def channels(self) -> list[Channel]:
        return list(self._channels.values())

    def _take(self, rec: Any, topics: set[str] | None, pending: dict[int, list[Any]]) -> None:
        if isinstance(rec, Schema):
            self._schemas[rec.id] = rec
        elif isinstance(rec, McapChannel):
            sc = self._schemas.get(rec.schema_id)
            self._mcap_channels[rec.id] = rec
            self._channels[rec.id] = Channel(
                key=(0, rec.id),
                topic=rec.topic,
                type=sc.name if sc else "",
                encoding=rec.message_encoding,
                schema_encoding=sc.encoding if sc else "",
                schema=bytes(sc.data) if sc else b"",
            )
        elif isinstance(rec, Message):
            ch = self._channels.get(rec.channel_id)
            if ch is not None and (topics is None or ch.topic in topics):
                pending.setdefault(rec.channel_id, []).append(rec)

    def batches(self, topics: set[str] | None = None) -> Iterator[RawBatch]:
        """Messages of ``topics`` as they arrive: a batch per channel each time the file pauses."""
        pending: dict[int, list[Any]] = {}
        done = False
        while not done:
            try:
                rec = self._queue.get(timeout=POLL_S)
            except queue.Empty:
                rec = None
            if rec is _END:
                done = True
            elif rec is not None:
                self._take(rec, topics, pending)
            if pending and (
                done or rec is None or self._file.waiting.is_set() or sum(map(len, pending.values())) >= 4096
            ):
                for cid, msgs in pending.items():
                    yield batch_of(
                        self._channels[cid],
                        [m.log_time for m in msgs],
                        [m.publish_time for m in msgs],
                        [m.data for m in msgs],
                    )
                pending = {}
        if self.error is not None:
            raise RecordingError(f"{self.path} is corrupt where it was being read ({self.error}).") from self.error

    def raw(self, topics: set[str] | None = None, *, ordered: bool = True) -> Iterator[RawTuple]:
        for b in self.batches(topics):
            for i in range(len(b)):
                yield b.channel, int(b.log_ns[i]), int(b.pub_ns[i]), 0, b.data(i)

    def decoder(self, channel: Channel) -> Callable[[bytes], Any]:
        cid = channel.key[1]
        dec = self._decoders.get(cid)
        if dec is None:
            if self._factories is None:
                self._factories = decoder_factories()
            mc = self._mcap_channels[cid]
            dec = decoder_for(mc, self._schemas.get(mc.schema_id), self._factories, channel, self.path)
            self._decoders[cid] = dec
        return dec

    def close(self) -> None:
        self.stop.set()
        self._thread.join(timeout=5)
        self._fh.close()
