"""MCAP files (one, or several of a split bag) as a `Source`, robust to incomplete files.

Three ways in, tried in order:
1. the summary is complete (chunk indexes, every channel's schema): mcap's indexed reader;
2. otherwise (no summary, schemas not repeated in it, ...): mcap's `StreamReader` over the
   whole file, sorted by log time where order is asked for (ties keep file order);
3. the file ends early (a robot lost power: no summary, no footer): every complete record
   before the cut is kept, including the complete messages of a cut chunk (its compressed
   prefix is decompressed as far as it goes), and a warning says how much was recovered, as
   ``mcap recover`` does. A record that is complete but unreadable is corruption: an error.

Decoders come from factories with mcap's ``decoder_for``, one set per file (their caches are
keyed by schema id): mcap_ros2's and mcap_protobuf's (they build classes from the parsed
schema, no source), and for ROS 1 rosbags' type system (`ros1_decoder`; mcap_ros1's genpy
imported each schema as generated code). JSON channels are decoded with the standard library.
"""

from __future__ import annotations

import contextlib
import heapq
import io
import json
import struct
import zlib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel as McapChannel
from mcap.records import DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from proprio_logs.errors import RecordingError, UnsupportedFormatError, one_line
from proprio_logs.ingest.batch import BAG_BATCH, RawBatch, batch_of
from proprio_logs.ingest.mcap.chunks import ChunkSkipper, chunk_batches, cut_chunk, index_log_times
from proprio_logs.ingest.source import Channel, RawTuple, Source

MAGIC = b"\x89MCAP0\r\n"
_OPCODES = frozenset(range(0x01, 0x10))
"""The record opcodes of the MCAP spec: a cut record has one of them, random bytes rarely."""
_READ_ERRORS = (EOFError, struct.error, ValueError, KeyError, UnicodeDecodeError, OverflowError, MemoryError)


def _mcap_errors() -> tuple[type[BaseException], ...]:
    return (McapError, *_READ_ERRORS)


@dataclass
class _Scan:
    """Result of a sequential pass: records in file order and how the file ended."""

    schemas: dict[int, Any] = field(default_factory=dict)
    channels: dict[int, Any] = field(default_factory=dict)
    messages: list[Any] = field(default_factory=list)
    count: int = 0
    truncated_at: int | None = None
    size: int = 0
    reach: int = 0
    """How far into the file the recovered records reach (into a cut chunk's compressed data)."""

    def take(self, records: Iterable[Any]) -> Iterator[Any]:
        """Note the schemas and channels among ``records``, count and yield their messages."""
        for r in records:
            if isinstance(r, Schema):
                self.schemas[r.id] = r
            elif isinstance(r, McapChannel):
                self.channels[r.id] = r
            elif isinstance(r, Message):
                self.count += 1
                yield r


class McapFile:
    """One MCAP file: summary check, indexed or sequential reading, truncation recovery."""

    def __init__(self, path: Path, index: int = 0) -> None:
        self.path = path
        self.index = index
        self.size = path.stat().st_size
        self._fh = path.open("rb")
        self.warnings: list[str] = []
        with_magic = self._fh.read(8)
        if with_magic != MAGIC:
            self._fh.close()
            raise UnsupportedFormatError(
                f"{path} is not an MCAP file (it does not start with the MCAP magic bytes); "
                f"give a .mcap, .bag or rosbag2 folder."
            )
        self._summary: Any = None
        self._scan: _Scan | None = None
        self._summary_ok = self._read_summary()
        self._factories: list[Any] | None = None

    # ------------------------------------------------------------------ structure
    def _read_summary(self) -> bool:
        self._fh.seek(0)
        try:
            summary = make_reader(self._fh).get_summary()
        except (*_mcap_errors(), OSError):  # type: ignore[misc]  # OSError: too short to hold a footer
            return False
        if summary is None or not self._summary_crc_ok():
            return False
        self._summary = summary
        # The indexed reader needs every channel a chunk refers to (known from the statistics
        # and the chunk indexes' message-index offsets) and every such channel's schema.
        used: set[int] = set(summary.statistics.channel_message_counts) if summary.statistics else set()
        for ci in summary.chunk_indexes:
            used |= set(ci.message_index_offsets)
        return (
            bool(summary.chunk_indexes)
            and bool(used)
            and used <= set(summary.channels)
            and all(c.schema_id == 0 or c.schema_id in summary.schemas for c in summary.channels.values())
            and all(self._within(ci) for ci in summary.chunk_indexes)
        )

    def _summary_crc_ok(self) -> bool:
        """The footer's summary CRC matches the summary section (mcap's reader does not check it): a
        damaged summary is not trusted, the file is read record by record, and a warning says so."""
        self._fh.seek(self.size - 37)
        foot = self._fh.read(29)
        if len(foot) < 29 or foot[0] != 0x02:
            return True  # mcap's reader found a footer: a short file's is checked by it
        start, _offsets, crc = struct.unpack_from("<QQI", foot, 9)
        if not crc or not 8 <= start < self.size - 37:
            return True
        self._fh.seek(start)
        if zlib.crc32(self._fh.read(self.size - 12 - start)) == crc:
            return True
        self.warnings.append(
            f"{self.path}: its summary section (from byte {start}) is corrupt (its CRC does not match its data); "
            f"the file was read record by record instead."
        )
        return False

    def _within(self, ci: Any) -> bool:
        """A chunk index whose chunk and message indexes lie inside the file (else the summary is
        damaged, and a sequential read is the honest one: no read of a length it made up)."""
        end = ci.chunk_start_offset + ci.chunk_length
        return (
            8 <= ci.chunk_start_offset
            and 9 <= ci.chunk_length
            and end + ci.message_index_length <= self.size
            and all(end <= o < end + ci.message_index_length for o in ci.message_index_offsets.values())
        )

    def scan(self, topics: set[str] | None = None) -> _Scan:
        """One sequential pass: schemas, channels, the messages of ``topics`` (None: all) in file
        order, the count of all messages and where the file was cut. Structure is cached."""
        scan = _Scan(size=self.size)
        for rec in self._records(scan):
            if isinstance(rec, Message):
                ch = scan.channels.get(rec.channel_id)
                if topics is None or (ch is not None and ch.topic in topics):
                    scan.messages.append(rec)
        return scan

    def _records(self, scan: _Scan) -> Iterator[Any]:
        """Schema, Channel and Message records in file order (chunks opened), filling ``scan``'s
        schemas, channels, count and cut; a cut tail is recovered, a damaged chunk skipped with a
        warning. Memory: one chunk."""
        self._fh.seek(0)
        reader = StreamReader(self._fh, emit_chunks=True, record_size_limit=self.size)
        good_end = 8
        records = reader.records
        footer_seen = summary = False
        skipped: list[str] = []
        chunks = ChunkSkipper(self.path, skipped)
        while True:
            try:
                rec = next(records)
            except StopIteration:
                break
            except _mcap_errors() as err:
                if footer_seen:
                    break  # the closing magic is damaged: every record was read
                try:
                    yield from self._recover_tail(scan, good_end, err)
                except RecordingError:
                    if not summary:
                        raise
                    skipped.append(
                        f"{self.path}: its summary section is corrupt at byte {good_end} ({one_line(err)}); every "
                        f"message before it was read."
                    )
                break
            start, good_end = good_end, reader._stream.count  # noqa: SLF001 (absolute offset after the record)
            opened = chunks.open(rec, start)
            if not summary:  # the summary repeats the data section's schemas and channels (or damages them)
                yield from scan.take(opened)
            summary = summary or isinstance(rec, DataEnd)
            if isinstance(rec, Footer):
                footer_seen = True
        chunks.close()
        if self._scan is None:
            self._scan = _Scan(scan.schemas, scan.channels, [], scan.count, scan.truncated_at, scan.size, scan.reach)
            self.warnings += skipped

    def _structure(self) -> _Scan:
        return self._scan if self._scan is not None else self.scan(set())

    def _recover_tail(self, scan: _Scan, good_end: int, err: BaseException) -> Iterator[Any]:
        """The record starting at ``good_end`` failed: truncation (recover) or corruption (raise)."""
        self._fh.seek(good_end)
        head = self._fh.read(9)
        if good_end == 8 and len(head) == 9 and head[0] != Opcode.HEADER:
            raise RecordingError(
                f"{self.path} is corrupt: the MCAP magic bytes are followed by no Header record (opcode "
                f"{head[0]:#04x} at byte 8), so nothing in it can be trusted; is it an MCAP file?"
            ) from err
        if len(head) == 9:
            opcode, length = struct.unpack("<BQ", head)
            if scan.count == 0 and (opcode not in _OPCODES or length >= 1 << 40):
                raise RecordingError(
                    f"{self.path} is corrupt: after byte {good_end} comes no MCAP record (opcode {opcode:#04x}, "
                    f"length {length}) and nothing before it holds a message; is it an MCAP file?"
                ) from err
            if good_end + 9 + length <= self.size:
                raise RecordingError(
                    f"{self.path} is corrupt: the record at byte {good_end} cannot be read ({one_line(err)}); "
                    f"try `mcap recover` on it."
                ) from err
        scan.truncated_at = scan.reach = good_end
        if len(head) == 9 and opcode == Opcode.CHUNK:
            kept, used = cut_chunk(self._fh.read())
            if kept:
                scan.reach = good_end + 9 + used
            yield from scan.take(kept)

    def channels(self) -> dict[int, Any]:
        if self._summary is not None and self._summary_ok:
            return dict(self._summary.channels)
        return self._structure().channels

    def schemas(self) -> dict[int, Any]:
        if self._summary is not None and self._summary_ok:
            return dict(self._summary.schemas)
        return self._structure().schemas

    @property
    def truncated_at(self) -> int | None:
        return None if self._summary_ok else self._structure().truncated_at

    @property
    def recovered_count(self) -> int:
        return self._structure().count

    @property
    def recovered_reach(self) -> int:
        """How many bytes from the start the recovered records take (see `cut_chunk`)."""
        return self._structure().reach

    # ------------------------------------------------------------------ messages
    def messages(self, topics: set[str] | None, ordered: bool) -> Iterator[tuple[Any, Any]]:
        """(mcap Channel, mcap Message), in log-time order if ``ordered`` (ties: file order).

        An indexed file is always read in log-time order: mcap's unordered read holds every
        matching message before it yields the first, its ordered one a few chunks.
        """
        if self._summary_ok:
            self._fh.seek(0)
            reader = make_reader(self._fh, validate_crcs=True)
            try:
                for _schema, channel, message in reader.iter_messages(
                    topics=sorted(topics) if topics is not None else None, log_time_order=True
                ):
                    yield channel, message
            except _mcap_errors() as err:
                raise RecordingError(f"{self.path} is corrupt: {one_line(err)}; try `mcap recover` on it.") from err
            return
        scan = self.scan(topics)
        msgs = scan.messages
        if ordered:
            msgs = sorted(msgs, key=lambda m: m.log_time)
        chans = self.channels()
        for m in msgs:
            ch = chans.get(m.channel_id)
            if ch is not None:
                yield ch, m

    def batches(
        self, topics: set[str] | None
    ) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """``(channel id, log ns, publish ns, buffer, data starts, data sizes)`` in file order:
        per chunk from the index where the summary is complete, else from one sequential pass
        in groups of `BAG_BATCH` messages per channel. Memory: a chunk (or a group)."""
        if self._summary_ok:
            chans = self._summary.channels
            wanted = {cid for cid, c in chans.items() if topics is None or c.topic in topics}
            yield from chunk_batches(self._fh, self._summary, wanted, self.path, self.warnings)
            return
        pending: dict[int, list[Any]] = {}
        scan = _Scan(size=self.size)
        for rec in self._records(scan):
            ch = scan.channels.get(rec.channel_id)
            if ch is None or (topics is not None and ch.topic not in topics):
                continue
            group = pending.setdefault(rec.channel_id, [])
            group.append(rec)
            if len(group) >= BAG_BATCH:
                yield self._group(rec.channel_id, pending.pop(rec.channel_id))
        for cid, group in pending.items():
            yield self._group(cid, group)

    def index_log_times(self, topics: set[str] | None) -> dict[int, list[np.ndarray]] | None:
        """Log times per channel from the message indexes alone (None: read the chunks instead)."""
        if not self._summary_ok:
            return None
        wanted = {cid for cid, c in self._summary.channels.items() if topics is None or c.topic in topics}
        return index_log_times(self._fh, self._summary, wanted)

    def _group(
        self, cid: int, msgs: list[Any]
    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        try:
            b = batch_of(None, [m.log_time for m in msgs], [m.publish_time for m in msgs], [m.data for m in msgs])  # type: ignore[arg-type]
        except OverflowError:
            raise RecordingError(
                f"{self.path} is corrupt: a message of channel {cid} has a time past 2^63 ns (after the year "
                f"2262); try `mcap recover` on it."
            ) from None
        return cid, b.log_ns, b.pub_ns, b.buf, b.start, b.size

    def message_count(self, topics: set[str]) -> int | None:
        """From the summary's statistics; None without them (a damaged or summary-less file)."""
        stats = self._summary.statistics if self._summary is not None and self._summary_ok else None
        if stats is None:
            return None
        chans = self._summary.channels
        return sum(
            int(n) for cid, n in stats.channel_message_counts.items() if cid in chans and chans[cid].topic in topics
        )

    def close(self) -> None:
        self._fh.close()


def decoder_factories() -> list[Any]:
    """Decoder factories for ROS 2 (mcap_ros2), ROS 1 (rosbags) and protobuf, one set per file."""
    from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoders
    from mcap_ros2.decoder import DecoderFactory as Ros2Decoders

    from proprio_logs.ingest.mcap.ros1_decoder import Ros1Decoders

    return [Ros2Decoders(), Ros1Decoders(), ProtobufDecoders()]


def _library_decoder(channel: Any, schema: Any, factories: list[Any]) -> Callable[[bytes], Any] | None:
    if channel.message_encoding == "json":
        return json.loads
    for factory in factories:
        dec = factory.decoder_for(channel.message_encoding, schema)
        if dec is not None:
            return dec  # type: ignore[no-any-return]
    return None


def decoder_for(
    mcap_channel: Any, schema: Any, factories: list[Any], channel: Channel, path: Path
) -> Callable[[bytes], Any]:
    """The library decoder of one MCAP channel, or the error that says why there is none."""
    said = io.StringIO()
    try:
        # the support packages print what they cannot parse: the error below says it once
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            dec = _library_decoder(mcap_channel, schema, factories)
    except Exception as err:  # noqa: BLE001 (a schema the support packages cannot parse is bad input)
        raise RecordingError(
            f"{path} is corrupt or mislabelled: the schema of topic {channel.topic} "
            f"({channel.type or 'unnamed'}) cannot be parsed ({type(err).__name__}: {one_line(err)[:300]})."
        ) from err
    if dec is None:
        raise UnsupportedFormatError(
            f"Topic {channel.topic} in {path} uses message encoding {channel.encoding!r} "
            f"(schema encoding {channel.schema_encoding or 'none'!r}), which proprio-logs cannot "
            f"decode; supported: cdr (ros2msg), ros1 (ros1msg), json, protobuf. Re-record it with "
            f"a standard serialisation or drop the topic from the profile."
        )
    return dec


_FORMATS = {"cdr": "mcap-ros2", "ros1": "mcap-ros1", "json": "mcap-json", "protobuf": "mcap-protobuf"}


class McapSource(Source):
    """One or several MCAP files read as one recording (merged in log-time order)."""

    def __init__(self, paths: list[Path], *, format: str | None = None) -> None:
        self.name = ", ".join(str(p) for p in paths)
        self.files: list[McapFile] = []
        try:
            for i, p in enumerate(paths):
                self.files.append(McapFile(p, i))
        except BaseException:
            self.close()
            raise
        self.warnings: list[str] = []
        self._channels: list[Channel] | None = None
        self._by_key: dict[tuple[int, int], Channel] = {}
        encodings = {c.encoding for c in self.channels()}
        self.format = format or (_FORMATS.get(next(iter(encodings)), "mcap") if len(encodings) == 1 else "mcap")

    def channels(self) -> list[Channel]:
        if self._channels is None:
            out: list[Channel] = []
            for f in self.files:
                schemas = f.schemas()
                for cid, ch in sorted(f.channels().items()):
                    sc = schemas.get(ch.schema_id)
                    c = Channel(
                        key=(f.index, cid),
                        topic=ch.topic,
                        type=sc.name if sc else "",
                        encoding=ch.message_encoding,
                        schema_encoding=sc.encoding if sc else "",
                        schema=bytes(sc.data) if sc else b"",
                    )
                    self._by_key[(f.index, cid)] = c
                    out.append(c)
            self._channels = out
        return self._channels

    def file_warnings(self) -> list[str]:
        """Sentences for damaged files: chunks skipped, files that ended early (how much was recovered)."""
        out = list(self.warnings)
        for f in self.files:
            out += f.warnings
            cut = f.truncated_at
            if cut is not None:
                n, reach = f.recovered_count, f.recovered_reach
                out.append(
                    f"{f.path} is truncated (no summary or footer; it ends inside the record at byte "
                    f"{cut} of {f.size}): recovered {n} complete messages from the first {reach} bytes "
                    f"({100.0 * reach / max(f.size, 1):.1f}%); anything after is lost."
                )
        return out

    def raw(self, topics: set[str] | None = None, *, ordered: bool = True) -> Iterator[RawTuple]:
        self.channels()

        def one(f: McapFile) -> Iterator[RawTuple]:
            for ch, m in f.messages(topics, ordered):
                c = self._by_key.get((f.index, ch.id))
                if c is None:
                    continue
                yield c, int(m.log_time), int(m.publish_time), int(m.sequence), m.data

        if len(self.files) == 1:
            yield from one(self.files[0])
        elif ordered:
            yield from heapq.merge(*(one(f) for f in self.files), key=lambda r: r[1])
        else:
            for f in self.files:
                yield from one(f)

    def batches(self, topics: set[str] | None = None) -> Iterator[RawBatch]:
        """Undecoded messages of ``topics`` per chunk and channel, file by file (see `McapFile.batches`)."""
        self.channels()
        for f in self.files:
            for cid, log_ns, pub_ns, buf, start, size in f.batches(topics):
                c = self._by_key.get((f.index, cid))
                if c is not None:
                    yield RawBatch(c, log_ns, pub_ns, buf, start, size)

    def index_log_times(self, topics: set[str] | None = None) -> dict[str, list[np.ndarray]] | None:
        """Log times per topic from every file's message indexes, or None if any file lacks them."""
        self.channels()
        out: dict[str, list[np.ndarray]] = {}
        for f in self.files:
            got = f.index_log_times(topics)
            if got is None:
                return None
            for cid, parts in got.items():
                c = self._by_key.get((f.index, cid))
                if c is not None:
                    out.setdefault(c.topic, []).extend(parts)
        return out

    def message_count(self, topics: set[str]) -> int | None:
        counts = [f.message_count(topics) for f in self.files]
        return None if any(c is None for c in counts) else sum(c for c in counts if c is not None)

    def decoder(self, channel: Channel) -> Callable[[bytes], Any]:
        f = self.files[channel.key[0]]
        if f._factories is None:  # noqa: SLF001 (one set of factories per file: their caches key on schema ids)
            f._factories = decoder_factories()  # noqa: SLF001
        mc = f.channels()[channel.key[1]]
        return decoder_for(mc, f.schemas().get(mc.schema_id), f._factories, channel, f.path)  # noqa: SLF001

    def close(self) -> None:
        for f in self.files:
            f.close()
