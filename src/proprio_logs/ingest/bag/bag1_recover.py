"""A ROS 1 bag without a usable index, re-indexed into a temporary bag as ``rosbag reindex`` does.

rosbags reads indexed bags only, and a recorder that loses power leaves none: the bag header's
``index_pos`` is still 0, or points past the end, or the index after the chunks is cut. The
records are read in file order instead (each is ``header_len u32, header, data_len u32,
data``; ROS wiki Bags/Format/2.0): every chunk's connection and message records, and the
connection records outside chunks. Messages go, one at a time and in file order, to rosbags'
own writer in a temporary folder, whose bag then reads like any other; the input is never
written. Unlike ``rosbag reindex``, the complete messages of the chunk the file ends inside
are kept too (its compressed prefix is decompressed as far as it goes), as for a cut MCAP.
A chunk whose data length runs past the end of the file, while its data (the header's ``size``
uncompressed, or the compressed stream's own end) ends inside it, has a damaged length field:
it is read to where its data ends and the walk goes on after it, with the repair in the warning.

Memory: one decompressed piece (1 MiB) plus the record being read, and the writer's chunk.
"""

from __future__ import annotations

import bz2
import io
import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import lz4.frame

from proprio_logs.errors import RecordingError

MAGIC = b"#ROSBAG V2.0\n"
PIECE = 1 << 20
MAX_HEADER = 16 << 20
"""Record headers hold a few short fields; a longer one is a damaged length field."""
MAX_RECORD = 1 << 30

_OP_MSG, _OP_BAGHEADER, _OP_CHUNK, _OP_CONNECTION = 2, 3, 5, 7
_U32 = struct.Struct("<I")
_CUT_CHUNK = "the file ends inside a chunk"


_MSGTYPE = re.compile(r"[A-Za-z][A-Za-z0-9_]*/(msg/)?[A-Za-z][A-Za-z0-9_]*")
"""A connection's message type as a bag writes it (``pkg/Type``; ``pkg/msg/Type`` seen too)."""


class _Stop(Exception):
    """The scan cannot go on at ``pos``: the file ends inside a record (``cut``) or it is damaged."""

    def __init__(self, pos: int, detail: str, *, cut: bool, reach: int | None = None) -> None:
        super().__init__(detail)
        self.pos, self.detail, self.cut = pos, detail, cut
        self.reach = pos if reach is None else reach


@dataclass(frozen=True)
class Reindexed:
    """What `reindex` recovered from ``source`` into the indexed bag at ``path``."""

    source: Path
    path: Path
    messages: int
    size: int
    stop: int
    """Byte offset of the first record that could not be read (``size`` if none)."""
    reach: int
    """How far into the file the recovered records reach (beyond ``stop`` in a cut chunk)."""
    cut: bool
    detail: str
    reason: str
    inside: str = "record"
    """What the file ends inside: a ``record``, or a ``chunk`` whose complete messages were kept."""
    repairs: tuple[str, ...] = ()
    """Damaged length fields read around (see the module's docstring), one clause each."""

    def warning(self) -> str:
        """One sentence in the words of the MCAP truncation warning."""
        share = (
            f"recovered {self.messages} complete messages from the first {self.reach} bytes "
            f"({100.0 * self.reach / max(self.size, 1):.1f}%); anything after is lost."
        )
        reason = "; ".join((self.reason, *self.repairs))
        if self.stop >= self.size and self.repairs:
            return f"{self.source} is damaged ({reason}): read to its end, {self.messages} complete messages recovered."
        if self.stop >= self.size:
            return f"{self.source} is truncated ({reason}; it ends after a complete record): {share}"
        if self.cut:
            return (
                f"{self.source} is truncated ({reason}; it ends inside the {self.inside} at byte "
                f"{self.stop} of {self.size}): {share}"
            )
        return (
            f"{self.source} is damaged ({reason}; the record at byte {self.stop} of {self.size} "
            f"is unreadable: {self.detail}): {share}"
        )


def _header(raw: bytes) -> Any:
    """rosbags' own parsing of a record header (``raw`` without its length prefix)."""
    from rosbags.rosbag1.reader import Header

    return Header.read(io.BytesIO(_U32.pack(len(raw)) + raw))


def _read_at(fh: BinaryIO, pos: int, n: int) -> bytes:
    fh.seek(pos)
    return fh.read(n)


def _index_pos(fh: BinaryIO) -> int | None:
    """The bag header's ``index_pos``, or None where the header is unreadable."""
    from rosbags.rosbag1 import ReaderError

    fh.seek(0)
    if fh.read(len(MAGIC)) != MAGIC:
        return None
    try:
        (hlen,) = _U32.unpack(fh.read(4))
        if hlen > MAX_HEADER:
            return None
        return int(_header(fh.read(hlen)).get_uint64("index_pos"))
    except (struct.error, ReaderError):
        return None


def index_problem(path: Path) -> str | None:
    """Why the bag header's index cannot be used (index_pos 0 or past the end), else None.

    None too when the header itself is unreadable: the ordinary reader then says why.
    """
    size = path.stat().st_size
    with path.open("rb") as fh:
        index_pos = _index_pos(fh)
    if index_pos == 0:
        return "its header has no index position: the recorder never finished it"
    if index_pos is not None and index_pos >= size:
        return f"its header puts the index at byte {index_pos}, past its end"
    return None


class _Out:
    """The repaired bag: rosbags' writer, opened at the first chunk (its compression decides)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.writer: Any = None
        self.pending: list[tuple[int, dict[str, Any]]] = []
        self.by_id: dict[int, Any] = {}
        self.by_args: dict[tuple[Any, ...], Any] = {}
        self.count = 0

    def open(self, compression: str) -> None:
        from rosbags.rosbag1 import Writer

        self.writer = Writer(self.path)
        if compression in ("bz2", "lz4"):
            self.writer.set_compression(Writer.CompressionFormat.LZ4)
        self.writer.open()
        for cid, info in self.pending:
            self._add(cid, info)
        self.pending.clear()

    def connection(self, cid: int, info: dict[str, Any]) -> None:
        if self.writer is None:
            self.pending.append((cid, info))
        elif cid not in self.by_id:
            self._add(cid, info)

    def _add(self, cid: int, info: dict[str, Any]) -> None:
        if cid in self.by_id:
            return
        args = tuple(sorted(info.items()))
        if args not in self.by_args:
            self.by_args[args] = self.writer.add_connection(**info)
        self.by_id[cid] = self.by_args[args]

    def message(self, cid: int, t_ns: int, data: bytes, pos: int) -> None:
        conn = self.by_id.get(cid)
        if conn is None:
            raise _Stop(
                pos, f"a message refers to connection {cid}, which no connection record before it defines", cut=False
            )
        self.writer.write(conn, t_ns, data)
        self.count += 1

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


def _connection(header: Any, data: bytes) -> tuple[int, dict[str, Any]]:
    from rosbags.typesys.msg import normalize_msgtype

    fields = _header(data)
    msgtype = fields.get_string("type")
    if not _MSGTYPE.fullmatch(msgtype):  # rosbags' writer asserts on what it cannot denormalise
        raise ValueError(f"its type {msgtype[:80]!r} is no ROS message type name")
    info: dict[str, Any] = {
        "topic": header.get_string("topic"),
        "msgtype": normalize_msgtype(msgtype),
        "msgdef": fields.get_string("message_definition"),
        "md5sum": fields.get_string("md5sum") or "*",
    }
    if "callerid" in fields:
        info["callerid"] = fields.get_string("callerid")
    if "latching" in fields and fields.get_string("latching"):
        info["latching"] = int(fields.get_string("latching"))
    return header.get_uint32("conn"), info


def _decompressor(compression: str) -> Any:
    """A streaming decompressor for a chunk's ``compression`` (None: stored as is)."""
    if compression == "none":
        return None
    if compression == "bz2":
        return bz2.BZ2Decompressor()
    if compression == "lz4":
        return lz4.frame.LZ4FrameDecompressor()
    raise ValueError(f"compression {compression!r} is none of none, bz2, lz4")


def _inflate(
    fh: BinaryIO, start: int, length: int, compression: str, limit: int, strict: bool
) -> Iterator[tuple[bytes, int]]:
    """A chunk's data in decompressed pieces, each with the file offset read so far.

    A cut compressed stream gives its decodable prefix.

    ``strict`` (a complete chunk): the stream must end exactly at ``length`` bytes in, ``limit`` out.
    """
    dec = _decompressor(compression)
    fh.seek(start)
    done = out = 0
    while done < length:
        raw = fh.read(min(PIECE, length - done))
        if not raw:
            break
        done += len(raw)
        if dec is None:
            out += len(raw)
            yield raw, start + done
            continue
        piece = dec.decompress(raw, max_length=PIECE)
        while True:
            out += len(piece)
            if out > limit:
                raise ValueError(f"it decompresses to more than the {limit} bytes its header declares")
            yield piece, start + done
            if dec.eof or dec.needs_input:
                break
            piece = dec.decompress(b"", max_length=PIECE)
        if dec.eof:
            break
    if strict and ((dec is not None and not dec.eof) or out != limit):
        raise ValueError(f"it decompresses to {out} bytes, not the {limit} its header declares")


def _records(pieces: Iterator[tuple[bytes, int]], limit: int, strict: bool) -> Iterator[tuple[Any, bytes, int, int]]:
    """(header, data, end in the stream, file offset read) of each complete record in a chunk.

    ``strict``: the stream must end with a complete record (else its cut tail is dropped).
    """
    buf = bytearray()
    base = 0
    for piece, read in pieces:
        buf += piece
        pos = 0
        while len(buf) - pos >= 4:
            (hlen,) = _U32.unpack_from(buf, pos)
            if hlen > min(MAX_HEADER, limit):
                raise ValueError(f"a record inside claims a {hlen}-byte header")
            if len(buf) - pos < 8 + hlen:
                break
            (dlen,) = _U32.unpack_from(buf, pos + 4 + hlen)
            if dlen > min(MAX_RECORD, limit):
                raise ValueError(f"a record inside claims {dlen} bytes of data")
            end = pos + 8 + hlen + dlen
            if len(buf) < end:
                break
            yield _header(bytes(buf[pos + 4 : pos + 4 + hlen])), bytes(buf[pos + 8 + hlen : end]), base + end, read
            pos = end
        base += pos
        del buf[:pos]
    if strict and buf:
        raise ValueError(f"its last {len(buf)} bytes are no complete record")


def _data_length(fh: BinaryIO, header: Any, start: int, size: int) -> int | None:
    """How many bytes from ``start`` a chunk's data takes by its own account (the header's
    ``size`` uncompressed, else where its compressed stream ends, decompressed to check), or
    None where that end is not inside the file of ``size`` bytes."""
    from rosbags.rosbag1 import ReaderError

    try:
        compression, usize = header.get_string("compression"), header.get_uint32("size")
        dec = _decompressor(compression)
    except (ReaderError, ValueError):
        return None
    if dec is None:
        return usize if start + usize <= size else None
    fh.seek(start)
    done = out = 0
    try:
        while not dec.eof:
            raw = b""
            if dec.needs_input:
                raw = fh.read(PIECE)
                if not raw:
                    return None  # the stream goes on past the end of the file: a cut chunk
                done += len(raw)
            out += len(dec.decompress(raw, max_length=PIECE))
            if out > usize:
                return None
    except (OSError, EOFError, ValueError, RuntimeError):
        return None
    return done - len(dec.unused_data)


def _chunk(fh: BinaryIO, pos: int, header: Any, start: int, length: int, complete: bool, out: _Out) -> int:
    """Every connection and message record of the chunk at ``pos``, in file order, into ``out``.

    Returns the file offset the records read reach (exact for an uncompressed chunk, else the
    compressed bytes read by then); a cut chunk ends quietly at its last complete record.
    """
    from rosbags.rosbag1 import ReaderError

    compression = header.get_string("compression")
    size = header.get_uint32("size")
    if out.writer is None:
        out.open(compression)
    limit = size if complete else MAX_RECORD
    reach = pos
    try:
        for rec, data, end, read in _records(
            _inflate(fh, start, length, compression, limit, complete), limit, complete
        ):
            reach = start + end if compression == "none" else read
            op = rec.get_uint8("op")
            if op == _OP_CONNECTION:
                out.connection(*_connection(rec, data))
            elif op == _OP_MSG:
                out.message(rec.get_uint32("conn"), rec.get_time("time"), data, pos)
    except _Stop:
        raise
    except (ReaderError, ValueError, OSError, EOFError, RuntimeError) as err:
        if complete:
            raise _Stop(pos, f"its chunk is corrupt ({type(err).__name__}: {err})", cut=False) from err
    return reach


def _after_zeros(fh: BinaryIO, pos: int, size: int) -> int:
    """The first non-zero byte from ``pos``: real bags have zero padding before their index."""
    while pos < size:
        block = _read_at(fh, pos, PIECE)
        zeros = len(block) - len(block.lstrip(b"\0"))
        pos += zeros
        if zeros < len(block):
            break
    return pos


def _scan(fh: BinaryIO, size: int, out: _Out, repairs: list[str]) -> None:
    """Walk the records after the bag header; raises `_Stop` where the walk cannot go on.
    ``repairs`` gets a clause per chunk whose damaged data length was read around."""
    from rosbags.rosbag1 import ReaderError

    pos = len(MAGIC)
    first = True
    while pos < size:
        head = _read_at(fh, pos, 4)
        if len(head) < 4:
            raise _Stop(pos, "the file ends inside a record's length", cut=True)
        (hlen,) = _U32.unpack(head)
        if hlen == 0 and not first:
            pos = _after_zeros(fh, pos, size)
            continue
        if pos + 8 + hlen > size:
            raise _Stop(pos, "the file ends inside a record's header", cut=hlen <= MAX_HEADER)
        if hlen > MAX_HEADER:
            raise _Stop(pos, f"a record claims a {hlen}-byte header", cut=False)
        raw = fh.read(hlen + 4)
        try:
            header = _header(raw[:hlen])
            op = header.get_uint8("op")
        except ReaderError as err:
            raise _Stop(pos, f"its header does not parse ({err})", cut=False) from err
        if first and op != _OP_BAGHEADER:
            raise _Stop(pos, "the first record is no bag header", cut=False)
        first = False
        (dlen,) = _U32.unpack(raw[hlen:])
        start = pos + 8 + hlen
        complete = start + dlen <= size
        if op == _OP_CHUNK:
            whole = complete and dlen > 0
            if dlen and not complete:
                real = _data_length(fh, header, start, size)
                if real is not None:
                    repairs.append(
                        f"the chunk at byte {pos} claims {dlen} bytes of data, past the file's end, but its data "
                        f"ends after {real}: read so"
                    )
                    dlen, whole = real, True
            try:
                reach = _chunk(fh, pos, header, start, dlen if whole else size - start, whole, out)
            except ReaderError as err:
                raise _Stop(pos, f"its chunk header does not parse ({err})", cut=False) from err
            if not whole:
                raise _Stop(pos, _CUT_CHUNK, cut=True, reach=reach)
        elif not complete:
            raise _Stop(pos, "the file ends inside a record", cut=True)
        elif op == _OP_CONNECTION:
            if dlen > MAX_HEADER:
                raise _Stop(pos, f"a connection record claims {dlen} bytes", cut=False)
            try:
                out.connection(*_connection(header, _read_at(fh, start, dlen)))
            except (ReaderError, ValueError) as err:
                raise _Stop(pos, f"its connection record does not parse ({err})", cut=False) from err
        pos = start + dlen


def _terminal_connections(fh: BinaryIO, size: int, out: _Out) -> None:
    """The connection records an index section starts with, as far as they go.

    ``rosbag reindex`` reads them first: some recorders wrote a connection there only.
    """
    from rosbags.rosbag1 import ReaderError

    pos = _index_pos(fh)
    while pos is not None and 0 < pos < size:
        head = _read_at(fh, pos, 4)
        if len(head) < 4:
            return
        (hlen,) = _U32.unpack(head)
        if hlen > MAX_HEADER or pos + 8 + hlen > size:
            return
        raw = fh.read(hlen + 4)
        (dlen,) = _U32.unpack(raw[hlen:])
        if dlen > MAX_HEADER or pos + 8 + hlen + dlen > size:
            return
        try:
            header = _header(raw[:hlen])
            if header.get_uint8("op") != _OP_CONNECTION:
                return
            out.connection(*_connection(header, fh.read(dlen)))
        except (ReaderError, ValueError):
            return
        pos += 8 + hlen + dlen


def reindex(path: Path, folder: Path, reason: str) -> Reindexed:
    """Recover the messages of the bag ``path`` into ``folder``/<name>.bag, indexed.

    ``reason`` says why its own index is not used (for the warning). Raises `RecordingError`
    when no complete message can be recovered.
    """
    size = path.stat().st_size
    out = _Out(folder / f"{path.stem or 'recovered'}.bag")
    stop: _Stop | None = None
    repairs: list[str] = []
    with path.open("rb") as fh:
        _terminal_connections(fh, size, out)
        try:
            _scan(fh, size, out, repairs)
        except _Stop as err:
            stop = err
    if out.count == 0:
        out.close()
        where = (
            f"the record at byte {stop.pos} of {size}: {stop.detail}; no complete message before it"
            if stop
            else f"its {size} bytes hold no complete message"
        )
        raise RecordingError(f"{path} is not a readable ROS bag ({reason}; {where}); is the file complete?")
    out.close()
    return Reindexed(
        path,
        out.path,
        out.count,
        size,
        stop.pos if stop else size,
        stop.reach if stop else size,
        bool(stop and stop.cut),
        stop.detail if stop else "",
        reason,
        "chunk" if stop and stop.detail == _CUT_CHUNK else "record",
        tuple(repairs),
    )
