"""A rosbag2 ``.db3`` cut short, its readable rows copied into a temporary ``.db3``.

A recorder that loses power mid-transaction leaves the SQLite file shorter than its header
says; SQLite then reports "database disk image is malformed" at the first missing page, and
rosbags' reader, which reads messages in timestamp order through an index, stops there or
earlier. Here every table is walked in rowid order instead, skipping the stretches that cannot
be read (the start of the next readable stretch is found by bisection), into a new file with
the same schema that rosbags reads like any other. The input is opened read-only and
immutable (no journal, no lock), so it is never written.

Memory: one batch of rows.
"""

from __future__ import annotations

import sqlite3
import struct
import urllib.parse
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import apsw

from proprio_logs.errors import RecordingError

MAGIC = b"SQLite format 3\x00"
BATCH = 512
_MAX_ROWID = 2**63 - 1


def _page_size(path: Path) -> int:
    with path.open("rb") as fh:
        head = fh.read(18)
    (page,) = struct.unpack(">H", head[16:18]) if len(head) == 18 else (4096,)
    return 65536 if page == 1 else page if page >= 512 and page & (page - 1) == 0 else 4096


def truncation(path: Path) -> str | None:
    """Why ``path`` is shorter than its SQLite header declares, or None if it is whole."""
    size = path.stat().st_size
    with path.open("rb") as fh:
        head = fh.read(100)
    if not head.startswith(MAGIC):
        return None
    if len(head) < 100:
        return f"it holds {size} bytes, less than the SQLite header's 100"
    page = _page_size(path)
    (pages,) = struct.unpack(">I", head[28:32])
    valid = head[24:28] == head[92:96] and pages > 0
    if valid and size < pages * page:
        return f"it holds {size} of the {pages * page} bytes its SQLite header declares"
    if page >= 512 and size % page:
        return f"its {size} bytes are no whole number of its {page}-byte pages"
    return None


@dataclass(frozen=True)
class Salvaged:
    """What `salvage` copied from ``source`` into ``path``."""

    source: Path
    path: Path
    messages: int
    size: int
    reason: str

    def warning(self) -> str:
        """One sentence in the words of the MCAP truncation warning."""
        return (
            f"{self.source} is truncated ({self.reason}): recovered {self.messages} complete messages, "
            f"every row SQLite can still read; the rest is lost."
        )


class _WholePages:
    """An apsw VFS that shows a file only up to its last whole page.

    SQLite fills a page the file ends inside with zeros, and a row whose bytes run into those
    zeros reads as real but is not; pages past the end then read as all zeros, which SQLite
    rejects as malformed.
    """

    def __init__(self, path: Path, page: int) -> None:
        limit = path.stat().st_size // page * page

        class File(apsw.VFSFile):  # type: ignore[misc]
            def xFileSize(self) -> int:
                return min(int(super().xFileSize()), limit)

            def xRead(self, amount: int, offset: int) -> bytes:
                if offset >= limit:
                    return b""
                return bytes(super().xRead(min(amount, limit - offset), offset))

        class Vfs(apsw.VFS):  # type: ignore[misc]
            def xOpen(self, name: Any, flags: list[int]) -> Any:
                return File("", name, flags)

        self.name = f"proprio-whole-pages-{uuid.uuid4().hex}"
        self.vfs = Vfs(self.name, "")
        uri = f"file:{urllib.parse.quote(str(path.absolute()))}?mode=ro&immutable=1"
        self.conn = apsw.Connection(uri, flags=apsw.SQLITE_OPEN_READONLY | apsw.SQLITE_OPEN_URI, vfs=self.name)
        self.conn.execute("PRAGMA writable_schema=ON")

    def query(self, sql: str, args: tuple = ()) -> list[tuple]:
        return [tuple(r) for r in self.conn.execute(sql, args)]

    def close(self) -> None:
        self.conn.close()
        self.vfs.unregister()


MAX_JUMPS = 256
"""Unreadable stretches a table's salvage jumps over before it stops: a file damaged all over
(not cut) would otherwise take a search per row."""


def _first_readable(src: _WholePages, table: str, after: int) -> int | None:
    """The smallest rowid at or above ``after`` whose row can be reached, past an unreadable stretch."""
    probe = f'SELECT rowid FROM "{table}" WHERE rowid >= ? ORDER BY rowid LIMIT 1'

    def at(x: int) -> int | None | bool:
        try:
            rows = src.query(probe, (x,))
        except (apsw.Error, UnicodeDecodeError):  # a damaged TEXT cell is unreadable too
            return False
        if not rows:
            return None
        return int(rows[0][0]) if rows[0][0] is not None and int(rows[0][0]) >= x else False

    lo, step = after - 1, 1
    while True:
        hi = min(after - 1 + step, _MAX_ROWID)
        got = at(hi)
        if got is not False:
            break
        if hi == _MAX_ROWID:
            return None
        lo, step = hi, step * 2
    if got is None:
        return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        found = at(mid)
        if found is False:
            lo = mid
        else:
            hi, got = mid, got if found is None else found
    return got if isinstance(got, int) else None


def _rows(src: _WholePages, table: str) -> Iterator[list[tuple]]:
    """Batches of ``(rowid, *columns)`` in rising rowid order, skipping what cannot be read.

    A row out of order (a page that reads as a leaf but holds no real cells) ends a readable
    stretch as an error does.
    """
    query = f'SELECT rowid, * FROM "{table}" WHERE rowid > ? ORDER BY rowid LIMIT ?'
    last, batch = -_MAX_ROWID - 1, BATCH
    jumps = 0
    while True:
        try:
            rows: list[tuple] | None = src.query(query, (last, batch))
        except (apsw.Error, UnicodeDecodeError):  # a damaged TEXT cell is unreadable too
            rows = None
        if rows is not None:
            good = 0
            while (
                good < len(rows) and rows[good][0] is not None and rows[good][0] > (rows[good - 1][0] if good else last)
            ):
                good += 1
            if good:
                yield rows[:good]
                last, batch = int(rows[good - 1][0]), BATCH
            if good == len(rows):
                if not rows:
                    return
                continue
            if good:
                continue
        elif batch > 1:
            batch = max(1, batch // 8)
            continue
        jumps += 1
        if jumps > MAX_JUMPS:
            return  # damage everywhere: what was read is what is recovered, in bounded time
        nxt = _first_readable(src, table, last + 1)
        if nxt is None:
            return
        last, batch = nxt - 1, BATCH


def salvage(path: Path, folder: Path, reason: str) -> Salvaged:
    """Copy the readable rows of the rosbag2 storage file ``path`` into ``folder``/<name>.db3.

    Raises `RecordingError` when its tables cannot be read, or no message can.
    """
    out = folder / (path.stem + ".db3")
    src = _WholePages(path, _page_size(path))
    dst = sqlite3.connect(out)
    try:
        try:
            schema = src.query("SELECT type, name, sql FROM sqlite_master WHERE sql IS NOT NULL")
        except (apsw.Error, UnicodeDecodeError) as err:
            raise RecordingError(
                f"{path} is truncated ({reason}) and its table list is unreadable ({err}); "
                f"nothing can be recovered from it."
            ) from err
        tables = [name for kind, name, _ in schema if kind == "table" and not name.startswith("sqlite_")]
        if "messages" not in tables or "topics" not in tables:
            raise RecordingError(
                f"{path} is truncated ({reason}) and has no readable messages and topics tables; "
                f"nothing can be recovered from it."
            )
        for kind, name, sql in schema:
            if kind == "table" and name in tables:
                dst.execute(sql)
        counts = {}
        for table in tables:
            before = dst.total_changes
            for rows in _rows(src, table):
                marks = ", ".join("?" * (len(rows[0]) - 1))
                dst.executemany(f'INSERT OR IGNORE INTO "{table}" VALUES ({marks})', [r[1:] for r in rows])
            counts[table] = dst.total_changes - before
        for kind, _, sql in schema:
            if kind == "index":
                dst.execute(sql)
        dst.commit()
    finally:
        src.close()
        dst.close()
    if not counts["topics"] or not counts["messages"]:
        raise RecordingError(
            f"{path} is truncated ({reason}) and not one of its messages can be read; nothing can be recovered from it."
        )
    return Salvaged(path, out, counts["messages"], path.stat().st_size, reason)
