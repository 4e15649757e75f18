"""A ROS 1 bag cut short (a robot that lost power) keeps every complete message before the cut.

Bags are written by the real writers (RecordingWriter, rosbags' Writer for compressed chunks)
and by ROS 1 itself (../shared's fake_joint_state.bag), then cut at sampled points. Expected
messages come from the intact file: those whose record ends before the cut.
"""

from __future__ import annotations

import hashlib
import heapq
import json
import re
import struct
import tempfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import RecordingError
from proprio_logs.ingest import inspect, messages, open_recording
from proprio_logs.ingest.source import RawMessage

from .._gen import Readings, write_readings

runner = CliRunner()
WARNING = re.compile(
    r"^(?P<path>.+) is truncated \((?P<reason>.+); it ends (inside the (record|chunk) at byte (?P<stop>\d+) of "
    r"(?P<size>\d+)|after a complete record)\): recovered (?P<n>\d+) complete messages from the first (?P<reach>\d+) "
    r"bytes \(\d+\.\d%\); anything after is lost\.$"
)


def record_ends(path: Path) -> list[int]:
    """File offset where each message's record ends, in the order the reader yields them
    (uncompressed chunks: the record lies in the file as is)."""
    from rosbags.rosbag1 import Reader

    blob = path.read_bytes()
    with Reader(path) as r:
        out = []
        for entry in heapq.merge(*(r.indexes[c.id] for c in r.connections)):
            pos = r.chunks[entry.chunk_pos].datapos + entry.offset
            while True:  # connection records may precede the message at its index offset
                (hlen,) = struct.unpack_from("<I", blob, pos)
                (dlen,) = struct.unpack_from("<I", blob, pos + 4 + hlen)
                end = pos + 8 + hlen + dlen
                if b"op=\x02" in blob[pos + 4 : pos + 4 + hlen]:
                    break
                pos = end
            out.append(end)
    return out


def cut_copy(blob: bytes, path: Path, n: int) -> Path:
    path.write_bytes(blob[:n])
    return path


def sample_cuts(size: int, k: int, extra: tuple[int, ...] = ()) -> list[int]:
    return sorted({*(size * i // k for i in range(1, k)), *extra, size - 1, size - 2, 13, 4000, 4200})


def check_cut(path: Path, expected: list[RawMessage]) -> None:
    """Either exactly ``expected`` with the warning, or, if nothing, one clear error."""
    if not expected:
        with pytest.raises(RecordingError, match=rf"^{re.escape(str(path))} is not a readable ROS bag \(.+\); "
                                                 r"is the file complete\?$"):
            list(messages(path))
        return
    got = list(messages(path))
    assert got == expected
    meta = inspect(path)
    assert len(meta.warnings) == 1, meta.warnings
    m = WARNING.match(meta.warnings[0])
    assert m, meta.warnings[0]
    assert m["path"] == str(path) and int(m["n"]) == len(expected)
    assert sum(t.count for t in meta.topics.values()) == len(expected)


@pytest.fixture(scope="module")
def plain_bag(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> Path:
    return write_readings(tmp_path_factory.mktemp("bag") / "plain.bag", readings, "bag")


def test_every_complete_message_before_the_cut_is_recovered(tmp_path: Path, plain_bag: Path) -> None:
    blob = plain_bag.read_bytes()
    full = list(messages(plain_bag))
    ends = record_ends(plain_bag)
    assert len(ends) == len(full)
    cuts = sample_cuts(len(blob), 30, extra=(max(ends), max(ends) + 1, max(ends) + 40))
    for cut in cuts:
        path = cut_copy(blob, tmp_path / f"cut{cut}.bag", cut)
        check_cut(path, [m for m, end in zip(full, ends) if end <= cut])


def test_warning_names_the_reason_and_the_share(tmp_path: Path, plain_bag: Path) -> None:
    blob = plain_bag.read_bytes()
    mid = cut_copy(blob, tmp_path / "mid.bag", len(blob) // 2)
    (w,) = inspect(mid).warnings
    index_pos = struct.unpack_from("<Q", blob, blob.index(b"index_pos=") + 10)[0]
    assert w.startswith(f"{mid} is truncated (its header puts the index at byte {index_pos}, past its end; it ends "
                        f"inside the chunk at byte 4109 of {len(blob) // 2}): recovered ")
    last = cut_copy(blob, tmp_path / "last.bag", len(blob) - 1)
    (w,) = inspect(last).warnings
    assert w.startswith(f"{last} is truncated (its index is unreadable: Bag index looks damaged: Could not read uint32; "
                        f"it ends inside the record at byte ")


def test_nothing_recoverable_is_exit_2_with_one_line(tmp_path: Path, plain_bag: Path) -> None:
    blob = plain_bag.read_bytes()
    index_pos = struct.unpack_from("<Q", blob, blob.index(b"index_pos=") + 10)[0]
    path = cut_copy(blob, tmp_path / "head.bag", 3000)
    expected = (f"{path} is not a readable ROS bag (its header puts the index at byte {index_pos}, past its end; "
                f"the record at byte 13 of 3000: the file ends inside a record; no complete message before it); "
                f"is the file complete?")
    with pytest.raises(RecordingError, match=f"^{re.escape(expected)}$"):
        open_recording(path, "pepper")
    for args in (["info", "--json", str(path)], ["label", str(path), "-o", str(tmp_path / "x.csv")]):
        r = runner.invoke(app, args)
        assert r.exit_code == 2
        assert r.stderr.strip().splitlines() == [f"error: {expected}"]  # the file named once (issue 25, item 10)


def test_unfinished_recording_with_index_pos_zero(tmp_path: Path, plain_bag: Path) -> None:
    """What a recorder leaves while it records: a header whose index position is still 0."""
    blob = bytearray(plain_bag.read_bytes())
    at = blob.index(b"index_pos=") + 10
    blob[at : at + 8] = bytes(8)
    path = tmp_path / "live.bag"
    path.write_bytes(bytes(blob))
    assert list(messages(path)) == list(messages(plain_bag))
    (w,) = inspect(path).warnings
    assert w.startswith(f"{path} is truncated (its header has no index position: the recorder never finished it; it "
                        f"ends after a complete record): recovered {len(list(messages(plain_bag)))} complete messages")


@pytest.mark.parametrize("compression", ["lz4", "bz2"])
def test_compressed_chunks_cut_keep_complete_chunks_and_a_prefix(tmp_path: Path, plain_bag: Path, compression: str) -> None:
    from rosbags.rosbag1 import Reader, Writer

    src = tmp_path / f"{compression}.bag"
    with Reader(plain_bag) as r:
        w = Writer(src)
        w.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
        w.chunk_threshold = 16 * 1024
        w.open()
        conns = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest) for c in r.connections}
        for c, t, data in r.messages():
            w.write(conns[c.id], t, data)
        w.close()
    full = list(messages(src))
    assert full == list(messages(plain_bag))
    with Reader(src) as r:
        assert len(r.chunk_infos) > 5
        chunk_ends = [(r.chunks[ci.pos].datapos + r.chunks[ci.pos].datasize, sum(ci.connection_counts.values()))
                      for ci in r.chunk_infos]
    blob = src.read_bytes()
    for cut in sample_cuts(len(blob), 16):
        path = cut_copy(blob, tmp_path / f"cut{cut}.bag", cut)
        in_complete_chunks = sum(n for end, n in chunk_ends if end <= cut)
        try:
            got = list(messages(path))
        except RecordingError as err:
            assert in_complete_chunks == 0 and " is not a readable ROS bag (" in str(err)
            continue
        assert len(got) >= in_complete_chunks and got == full[: len(got)]
        m = WARNING.match(inspect(path).warnings[0])
        assert m and int(m["n"]) == len(got)


def test_input_untouched_and_temporary_copy_removed(tmp_path: Path, plain_bag: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    path = cut_copy(plain_bag.read_bytes(), tmp_path / "cut.bag", plain_bag.stat().st_size * 2 // 3)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    rec = open_recording(path, "pepper")
    assert len(rec.streams["joint"]) > 0 and "is truncated" in rec.meta.warnings[0]
    assert list(messages(path))
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.bag", "scratch"]
    assert list(scratch.iterdir()) == []


def test_cli_info_and_label_on_a_cut_bag(tmp_path: Path, plain_bag: Path) -> None:
    path = cut_copy(plain_bag.read_bytes(), tmp_path / "cut.bag", plain_bag.stat().st_size * 3 // 4)
    n = len(list(messages(path)))
    r = runner.invoke(app, ["info", "--json", str(path)])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert info["format"] == "bag" and sum(t["count"] for t in info["topics"]) == n
    assert WARNING.match(info["warnings"][0])
    out = tmp_path / "cut.csv"
    r = runner.invoke(app, ["label", str(path), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert out.is_file() and f"recovered {n} complete messages" in r.output


@pytest.fixture(scope="module")
def ros1_bag(shared: Path) -> Path:
    path = shared / "realbags" / "plotjuggler" / "fake_joint_state.bag"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    return path


def test_real_ros1_bag_cut_at_many_points(tmp_path: Path, ros1_bag: Path) -> None:
    """Written by ROS 1's recorder: one 786 kB uncompressed chunk, zero padding before its index."""
    blob = ros1_bag.read_bytes()
    full = list(messages(ros1_bag))
    ends = record_ends(ros1_bag)
    assert len(full) == len(ends) == 2725
    index_pos = struct.unpack_from("<Q", blob, blob.index(b"index_pos=") + 10)[0]
    for cut in sample_cuts(len(blob), 25, extra=(max(ends), max(ends) + 20, index_pos, index_pos + 30)):
        path = cut_copy(blob, tmp_path / f"cut{cut}.bag", cut)
        check_cut(path, [m for m, end in zip(full, ends) if end <= cut])


def test_reindexing_holds_a_chunk_not_the_bag(tmp_path: Path) -> None:
    """An 8 MB bag of 64 kB chunks, cut: re-indexing peaks near one writer chunk (1 MiB) plus a piece."""
    import tracemalloc

    from rosbags.rosbag1 import Writer

    from proprio_logs.ingest.bag.bag1_recover import index_problem, reindex

    src = tmp_path / "big.bag"
    w = Writer(src)
    w.chunk_threshold = 64 * 1024
    w.open()
    conn = w.add_connection("/blob", "std_msgs/msg/String", msgdef="string data", md5sum="992ce8a1687cec8c8bd883ec73ca41d1")
    for i in range(2000):
        w.write(conn, 10**9 + i * 10**6, struct.pack("<I", 4096) + bytes([i % 256]) * 4096)
    w.close()
    cut = cut_copy(src.read_bytes(), tmp_path / "cut.bag", src.stat().st_size * 9 // 10)
    out = tmp_path / "out"
    out.mkdir()
    tracemalloc.start()
    try:
        fixed = reindex(cut, out, index_problem(cut) or "test")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert fixed.messages > 1700
    assert peak < 4 * 1024 * 1024, peak  # the messages alone are 8 MB
