"""An indexed MCAP's messages, chunk by chunk, as numpy columns over each decompressed chunk.

The summary (mcap's reader) says where every chunk and its message indexes are; a chunk is
read with mcap's `Chunk` record, decompressed with zstandard/lz4 and checked against its CRC.
Where each message record starts comes from the chunk's MessageIndex records (or, for
writers that leave them out, a walk over the record headers), and the Message record's fixed
head (opcode 1, length 8, channel id 2, sequence 4, log time 8, publish time 8, then the data:
``mcap.records.Message``) is read for all of them at once. Memory is one chunk at a time.

A chunk that cannot be read (its compressed data or CRC is damaged, its records run past its
end) is skipped with a warning saying where it was and what it held, as ``mcap recover`` does;
the other chunks are still read. A chunk the file ends inside gives its complete records
(`cut_chunk`).
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import replace
from typing import Any, BinaryIO

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, MessageIndex, Schema
from mcap.stream_reader import breakup_chunk

from proprio_logs.errors import one_line

MESSAGE = 0x05
CHUNK = 0x06
MESSAGE_INDEX = 0x07
HEAD = 31
"""Bytes from a Message record's opcode to its data."""

_INDEX_ENTRY = np.dtype([("log_time", "<u8"), ("offset", "<u8")])

MAX_CHUNK_BYTES = 1 << 30
"""A chunk that claims to decompress to more is damaged (writers use 1-64 MiB): it is skipped,
never allocated, so a corrupt size field cannot take the machine's memory."""


def chunk_too_big(size: int) -> str:
    return f"it claims to decompress to {size} bytes, more than the {MAX_CHUNK_BYTES} any writer uses"


class BadChunk(Exception):
    """A chunk that cannot be read; its text says why."""


def decompress(chunk: Any) -> bytes:
    """A `mcap.records.Chunk`'s records, decompressed and CRC-checked (BadChunk otherwise)."""
    if chunk.uncompressed_size > MAX_CHUNK_BYTES:
        raise BadChunk(chunk_too_big(chunk.uncompressed_size))
    try:
        if chunk.compression == "zstd":
            data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            data = lz4.frame.decompress(chunk.data)
        elif chunk.compression == "":
            data = chunk.data
        else:
            raise BadChunk(f"unknown compression {chunk.compression!r}")
    except BadChunk:
        raise
    except Exception as err:  # noqa: BLE001 (zstandard and lz4 raise their own error types)
        raise BadChunk(f"its {chunk.compression} data cannot be decompressed ({type(err).__name__}: {err})") from err
    if len(data) != chunk.uncompressed_size:
        raise BadChunk(f"it decompresses to {len(data)} bytes, not the {chunk.uncompressed_size} its header says")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise BadChunk("its CRC does not match its data")
    return data  # type: ignore[no-any-return]


def walk(data: bytes, wanted: set[int]) -> dict[int, list[int]]:
    """Offsets of the Message records of ``wanted`` channels, by a walk over record headers."""
    out: dict[int, list[int]] = {}
    pos, n = 0, len(data)
    while pos < n:
        if pos + 9 > n:
            raise BadChunk(f"a record header at byte {pos} of its data is cut off")
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + length > n:
            raise BadChunk(f"the record at byte {pos} of its data runs past the chunk's end")
        if opcode == MESSAGE:
            if length < HEAD - 9:
                raise BadChunk(f"the message at byte {pos} of its data is too short")
            cid = struct.unpack_from("<H", data, pos + 9)[0]
            if cid in wanted:
                out.setdefault(cid, []).append(pos)
        pos += 9 + length
    return out


def _entries(blob: bytes, rel: int, cid: int) -> np.ndarray | None:
    """The (log_time, offset) entries of channel ``cid``'s MessageIndex record at ``blob[rel:]``
    (``mcap.records.MessageIndex``'s layout), or None where no such record is there."""
    if rel < 0 or rel + 15 > len(blob):
        return None
    opcode, _length, channel, records = struct.unpack_from("<BQHI", blob, rel)
    if opcode != MESSAGE_INDEX or channel != cid or records % 16 or rel + 15 + records > len(blob):
        return None
    return np.frombuffer(blob, dtype=_INDEX_ENTRY, count=records // 16, offset=rel + 15)


def _indexed(blob: bytes, base: int, offsets: dict[int, int], wanted: set[int]) -> dict[int, np.ndarray] | None:
    """Record offsets from the MessageIndex records after the chunk (None where they disagree)."""
    out = {}
    for cid in sorted(wanted & offsets.keys()):
        entries = _entries(blob, offsets[cid] - base, cid)
        if entries is None:
            return None
        out[cid] = np.sort(entries["offset"].astype(np.int64), kind="stable")
    return out


def index_log_times(fh: BinaryIO, summary: Any, wanted: set[int]) -> dict[int, list[np.ndarray]] | None:
    """Log times per wanted channel from the MessageIndex records alone, no chunk decompressed
    (what ``mcap info`` trusts too); None where a chunk has no message index or one is unreadable."""
    if not summary.chunk_indexes or any(not ci.message_index_offsets for ci in summary.chunk_indexes):
        return None
    out: dict[int, list[np.ndarray]] = {}
    for ci in summary.chunk_indexes:
        mine = wanted & ci.message_index_offsets.keys()
        if not mine:
            continue
        base = ci.chunk_start_offset + ci.chunk_length
        fh.seek(base)
        blob = fh.read(ci.message_index_length)
        for cid in sorted(mine):
            entries = _entries(blob, ci.message_index_offsets[cid] - base, cid)
            if entries is None:
                return None
            out.setdefault(cid, []).append(entries["log_time"].astype(np.int64))
    return out


def _heads(buf: np.ndarray, offs: np.ndarray, cid: int) -> tuple[np.ndarray, ...] | None:
    """(log, publish, data start, data size) of the Message records at ``offs``, or None where
    any of them is not a whole message of channel ``cid``."""
    if len(offs) and (offs.min() < 0 or offs.max() + HEAD > len(buf)):
        return None
    head = buf[offs[:, None] + np.arange(HEAD)[None, :]]
    length = head[:, 1:9].copy().view("<u8")[:, 0]
    ok = (head[:, 0] == MESSAGE) & (head[:, 9:11].copy().view("<u2")[:, 0] == cid)
    ok &= (length >= HEAD - 9) & (offs + 9 + length.astype(np.int64) <= len(buf))
    if not ok.all():
        return None
    log = head[:, 15:23].copy().view("<u8")[:, 0]
    pub = head[:, 23:31].copy().view("<u8")[:, 0]
    if (log >> 63).any() or (pub >> 63).any():
        return None  # past the year 2262: not a time, a damaged record
    return log.astype(np.int64), pub.astype(np.int64), offs + HEAD, length.astype(np.int64) - (HEAD - 9)


def chunk_warning(path: object, offset: int, start_ns: int, end_ns: int, err: BaseException | str, held: str) -> str:
    """The warning for a chunk skipped as corrupt: where it was, its log times (as its header or
    index says), why, and what was lost with it (``held``: "its 12 messages")."""
    why = one_line(err)
    return (
        f"{path}: the chunk at byte {offset} (log time {start_ns / 1e9:.3f}-{end_ns / 1e9:.3f} s) is corrupt "
        f"({why}); skipped it and {held}; the rest of the file was read."
    )


def held(count: int | None) -> str:
    """What a skipped chunk took with it, for `chunk_warning`."""
    if count is None:
        return "its messages (how many is unknown: no message index says)"
    return f"its {count} message{'' if count == 1 else 's'}"


class ChunkSkipper:
    """The one rule for a damaged chunk met in file order (a sequential read, a followed file):
    it is skipped, the MessageIndex records after it count the messages it held (None where
    none follow), and its `chunk_warning` goes to ``warnings`` once they end (or at `close`)."""

    def __init__(self, path: object, warnings: list[str]) -> None:
        self.path, self.warnings = path, warnings
        self._bad: tuple[int, Any, BaseException] | None = None
        self._lost: int | None = None

    def open(self, rec: Any, offset: int) -> list[Any]:
        """The records ``rec`` (a record starting at byte ``offset``) stands for: a chunk's,
        decompressed and checked as an indexed read checks them (`decompress`, so both say the
        same of a damaged chunk); none for a damaged chunk and its message indexes; any other
        record itself."""
        if self._bad is not None:
            if isinstance(rec, MessageIndex):
                self._lost = (self._lost or 0) + len(rec.records)
                return []
            self.close()
        if not isinstance(rec, Chunk):
            return [rec]
        try:
            return breakup_chunk(replace(rec, compression="", data=decompress(rec)))
        except Exception as err:  # noqa: BLE001 (a record running past the chunk's end raises mcap's or struct's)
            self._bad = (offset, rec, err)
            return []

    def close(self) -> None:
        """Say the skipped chunk still waiting for its warning, if any."""
        if self._bad is not None:
            offset, chunk, err = self._bad
            times = chunk.message_start_time, chunk.message_end_time
            self.warnings.append(chunk_warning(self.path, offset, *times, err, held(self._lost)))
            self._bad, self._lost = None, None


def cut_chunk(body: bytes, piece: int = 16384) -> tuple[list[Any], int]:
    """The complete Schema, Channel and Message records of a chunk the file ends inside, and how
    many bytes of ``body`` (the chunk record after its opcode and length) they take: the
    compressed data is decompressed ``piece`` bytes at a time, so the count is the input that
    had been fed when the last record came out (zstd and lz4 give a block at a time).

    A stream that fails to decompress before its cut is damaged: nothing of it is kept.
    """
    hdr = ReadDataStream(io.BytesIO(body))
    try:
        hdr.read8(), hdr.read8(), hdr.read8(), hdr.read4()
        compression = hdr.read_prefixed_string()
        hdr.read8()
    except (McapError, EOFError, struct.error, ValueError, UnicodeDecodeError):
        return [], 0
    begin = hdr.count
    if compression == "zstd":
        dec: Any = zstandard.ZstdDecompressor().decompressobj()
    elif compression == "lz4":
        dec = lz4.frame.LZ4FrameDecompressor()
    elif compression:
        return [], 0
    else:
        dec = None
    out: list[Any] = []
    data, pos, reach = bytearray(), 0, 0
    for fed in range(begin, len(body), piece):
        raw = body[fed : fed + piece]
        try:
            data += raw if dec is None else dec.decompress(raw)
        except Exception:  # noqa: BLE001 (zstandard and lz4 raise their own types)
            return [], 0
        while pos + 9 <= len(data):
            opcode, length = struct.unpack_from("<BQ", data, pos)
            if pos + 9 + length > len(data):
                break
            record = ReadDataStream(io.BytesIO(bytes(data[pos + 9 : pos + 9 + length])))
            try:
                if opcode == Opcode.MESSAGE:
                    out.append(Message.read(record, length))
                elif opcode == Opcode.CHANNEL:
                    out.append(Channel.read(record))
                elif opcode == Opcode.SCHEMA:
                    out.append(Schema.read(record))
            except (McapError, EOFError, struct.error, ValueError, UnicodeDecodeError):
                return out, reach
            pos += 9 + length
            reach = begin + pos if dec is None else fed + len(raw)
    return out, reach


def chunk_batches(
    fh: BinaryIO, summary: Any, wanted: set[int], path: object, warnings: list[str]
) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """``(channel id, log ns, publish ns, chunk bytes, data starts, data sizes)`` per chunk and
    wanted channel, chunks in the summary's order, messages in record order."""
    for ci in summary.chunk_indexes:
        mio = ci.message_index_offsets
        if mio and not wanted & mio.keys():
            continue
        fh.seek(ci.chunk_start_offset)
        blob = fh.read(ci.chunk_length + ci.message_index_length)
        try:
            if len(blob) < ci.chunk_length or ci.chunk_length < 9 or blob[0] != CHUNK:
                raise BadChunk("the file holds no chunk record where its index says")
            (length,) = struct.unpack_from("<Q", blob, 1)
            if 9 + length > ci.chunk_length:
                raise BadChunk("its record is longer than its index says")
            chunk = Chunk.read(ReadDataStream(io.BytesIO(memoryview(blob)[9 : 9 + length])))
            data = decompress(chunk)
            buf = np.frombuffer(data, dtype=np.uint8)
            offsets = _indexed(blob, ci.chunk_start_offset, mio, wanted) if mio else None
            heads = None
            if offsets is not None:
                heads = {cid: _heads(buf, o, cid) for cid, o in offsets.items()}
            if heads is None or any(h is None for h in heads.values()):
                found = walk(data, wanted)
                heads = {cid: _heads(buf, np.asarray(o, dtype=np.int64), cid) for cid, o in sorted(found.items())}
                if any(h is None for h in heads.values()):
                    raise BadChunk("a message record in it has a time past 2^63 ns (after the year 2262)")
        except (BadChunk, McapError, EOFError, struct.error, ValueError, UnicodeDecodeError, MemoryError) as err:
            said = _skipped(path, ci, blob, err)
            if said not in warnings:  # a second pass over the file finds the same chunk
                warnings.append(said)
            continue
        for cid, h in heads.items():
            if h is not None and len(h[0]):
                yield (cid, h[0], h[1], buf, h[2], h[3])


def _skipped(path: object, ci: Any, blob: bytes, err: BaseException) -> str:
    """The warning for a skipped chunk: where, which times, how many messages (from its index)."""
    count: int | None = 0
    for cid, off in ci.message_index_offsets.items():
        entries = _entries(blob, off - ci.chunk_start_offset, cid)
        if entries is None:
            count = None
            break
        count = (count or 0) + len(entries)
    if not ci.message_index_offsets:
        count = None
    return chunk_warning(path, ci.chunk_start_offset, ci.message_start_time, ci.message_end_time, err, held(count))
