"""A damaged file is read as far as it honestly can be and every command says what was lost.

- A ROS 1 bag whose chunk says it runs past the end of the file (issue 26, item 13) is re-read
  from its own chunk data, never "a bug".
- A corrupt MCAP chunk (a flipped bit in its compressed data, its CRC or its size fields; issue
  26, item 14) is skipped with a warning naming its byte offset and how many messages it held,
  in `info --json` (whose counts leave those messages out) and in label, fuse, diff-control and
  view -o; where nothing is left, the one-line error quotes that warning.
- A cut MCAP says how far into the file its recovered messages reach, and `--follow` on it
  reads what a plain read does (newcomer issue, item 5).

Files come from the project's writer, rosbags' writer and the shipped samples, damaged here.
"""

from __future__ import annotations

import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.ingest import inspect, messages, open_recording
from proprio_logs.ingest.follow import Follow
from proprio_logs.ingest.summary import summarize

from ._gen import Readings, write_readings

ROOT = Path(__file__).parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
runner = CliRunner()
SKIPPED = re.compile(
    r"^(?P<path>.+): the chunk at byte (?P<at>\d+) \(log time [\d.]+-[\d.]+ s\) is corrupt \((?P<why>.+)\); skipped it "
    r"and its (?P<n>\d+) messages?; the rest of the file was read\.$"
)


# ---------------------------------------------------------------------------- ROS 1: chunk length
def _bag_chunks(blob: bytes) -> list[tuple[int, int]]:
    """(record offset, offset of its data-length field) of every chunk record (ROS wiki Bags/Format/2.0)."""
    out, pos = [], 13
    while pos + 4 <= len(blob):
        (hlen,) = struct.unpack_from("<I", blob, pos)
        if hlen == 0:
            pos += 1  # the zero padding some recorders leave before the index
            continue
        (dlen,) = struct.unpack_from("<I", blob, pos + 4 + hlen)
        if b"op=\x05" in blob[pos + 4 : pos + 4 + hlen]:
            out.append((pos, pos + 4 + hlen))
        pos += 8 + hlen + dlen
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> dict[str, Path]:
    """The generated readings as bags of many small chunks, stored as is, with lz4 and with bz2."""
    from rosbags.rosbag1 import Reader, Writer

    folder = tmp_path_factory.mktemp("bags")
    plain = write_readings(folder / "plain.bag", readings, "bag")
    out = {}
    for compression in ("none", "lz4", "bz2"):
        dst = folder / f"{compression}.bag"
        with Reader(plain) as r:
            w = Writer(dst)
            if compression != "none":
                w.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
            w.chunk_threshold = 16 * 1024
            w.open()
            conns = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest) for c in r.connections}
            for c, t, data in r.messages():
                w.write(conns[c.id], t, data)
            w.close()
        out[compression] = dst
    return out


@pytest.mark.parametrize("compression", ["none", "lz4", "bz2"])
@pytest.mark.parametrize("which", ["first", "middle", "last"])
def test_bag_chunk_longer_than_the_file_is_read_from_its_own_data(
    tmp_path: Path, bags: dict[str, Path], compression: str, which: str
) -> None:
    src = bags[compression]
    blob = bytearray(src.read_bytes())
    chunks = _bag_chunks(bytes(blob))
    assert len(chunks) > 5
    at, field = chunks[{"first": 0, "middle": len(chunks) // 2, "last": -1}[which]]
    (true_len,) = struct.unpack_from("<I", blob, field)
    struct.pack_into("<I", blob, field, 2 * len(blob))
    bad = tmp_path / "long.bag"
    bad.write_bytes(bytes(blob))
    assert list(messages(bad)) == list(messages(src))
    (w,) = inspect(bad).warnings
    assert w.startswith(f"{bad} is damaged (its index is unreadable: a length field in it runs past the end of the file; ")
    assert f"the chunk at byte {at} claims {2 * len(blob)} bytes of data, past the file's end, but its data ends after {true_len}" in w
    assert w.endswith(f"read to its end, {len(list(messages(src)))} complete messages recovered.")
    r = runner.invoke(app, ["info", "--json", str(bad)])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["warnings"] == [w]
    out = tmp_path / "x.csv"
    r = runner.invoke(app, ["label", str(bad), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "is damaged" in r.output and "bug" not in r.output and out.is_file()


def test_bag_cut_inside_a_chunk_whose_length_is_damaged_too_is_truncated(tmp_path: Path, bags: dict[str, Path]) -> None:
    """The stream does not end inside the file: a real cut, read as the truncation it is."""
    src = bags["lz4"]
    blob = bytearray(src.read_bytes())
    at, field = _bag_chunks(bytes(blob))[3]
    struct.pack_into("<I", blob, field, 2 * len(blob))
    cut = tmp_path / "cut.bag"
    cut.write_bytes(bytes(blob[: field + 4 + 200]))
    (w,) = inspect(cut).warnings
    assert w.startswith(f"{cut} is truncated (") and f"it ends inside the chunk at byte {at} of" in w
    assert 0 < len(list(messages(cut))) < len(list(messages(src)))


# ---------------------------------------------------------------------------- MCAP: corrupt chunks
def _chunk_data_at(blob: bytes, chunk_start: int) -> int:
    """File offset of a chunk's compressed records (after its fixed fields, ``mcap.records.Chunk``)."""
    (clen,) = struct.unpack_from("<I", blob, chunk_start + 9 + 28)
    return chunk_start + 9 + 32 + clen + 8


def _index_counts(path: Path) -> list[int]:
    """Messages per chunk, as its message indexes count them."""
    from mcap.records import MessageIndex
    from mcap.stream_reader import StreamReader

    counts: list[int] = []
    with path.open("rb") as f:
        for rec in StreamReader(f, emit_chunks=True).records:
            if type(rec).__name__ == "Chunk":
                counts.append(0)
            elif isinstance(rec, MessageIndex) and counts:
                counts[-1] += len(rec.records)
    return counts


def _flipped(src: Path, dst: Path, at: int, bit: int = 3) -> Path:
    blob = bytearray(src.read_bytes())
    blob[at] ^= 1 << bit
    dst.write_bytes(bytes(blob))
    return dst


def _info(path: Path) -> dict:
    r = runner.invoke(app, ["info", "--json", str(path)])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


@pytest.mark.parametrize("offset", [60, 40_000, 100_000, 142_000])
def test_a_flipped_bit_in_the_only_chunk_warns_in_info_and_every_command_fails_saying_why(
    tmp_path: Path, offset: int
) -> None:
    """The issue's mutant: info said 1835 messages and nothing else, label blamed the recording."""
    with SAMPLE.open("rb") as f:
        (ci,) = make_reader(f).get_summary().chunk_indexes
    bad = _flipped(SAMPLE, tmp_path / "one.mcap", _chunk_data_at(SAMPLE.read_bytes(), ci.chunk_start_offset) + offset)
    info = _info(bad)
    (w,) = info["warnings"]
    m = SKIPPED.match(w)
    assert m and int(m["at"]) == ci.chunk_start_offset and int(m["n"]) == 1835 == sum(_index_counts(SAMPLE))
    assert sum(t["count"] for t in info["topics"]) == 0
    for args in (
        ["label", str(bad), "-o", str(tmp_path / "x.parquet")],
        ["fuse", str(bad), "-o", str(tmp_path / "f.parquet")],
        ["diff-control", str(bad)],
        ["view", str(bad), "-o", str(tmp_path / "v.rrd")],
    ):
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)
        (line,) = r.output.strip().splitlines()
        assert line.startswith("error: ") and "has 0 reading(s)" in line and f"Reading it warned: {w}" in line, line
        assert "Check that the topic was recorded" not in line and "bug" not in line


@pytest.fixture(scope="module")
def chunked(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> Path:
    return write_readings(tmp_path_factory.mktemp("m") / "chunked.mcap", readings, chunk_size=16_384)


@pytest.mark.parametrize("where", ["compressed data", "uncompressed size", "crc", "compressed size"])
def test_a_damaged_chunk_of_many_warns_in_every_command(tmp_path: Path, chunked: Path, where: str) -> None:
    with chunked.open("rb") as f:
        cis = make_reader(f).get_summary().chunk_indexes
    ci, counts = cis[2], _index_counts(chunked)
    assert len(cis) > 4 and len(counts) == len(cis)
    blob = bytearray(chunked.read_bytes())
    body = ci.chunk_start_offset + 9
    if where == "compressed size":  # shorter than the data: its zstd frame is cut (longer reads the same bytes)
        at = _chunk_data_at(bytes(blob), ci.chunk_start_offset) - 8
        struct.pack_into("<Q", blob, at, struct.unpack_from("<Q", blob, at)[0] - 32)
    else:
        at = {"compressed data": _chunk_data_at(bytes(blob), ci.chunk_start_offset) + 2000,
              "uncompressed size": body + 16, "crc": body + 24 + 1}[where]  # fmt: skip
        blob[at] ^= 1 << 5
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(blob))
    info = _info(bad)
    (w,) = info["warnings"]
    m = SKIPPED.match(w)
    assert m and m["path"] == str(bad) and int(m["at"]) == ci.chunk_start_offset and int(m["n"]) == counts[2]
    whole = _info(chunked)
    assert sum(t["count"] for t in info["topics"]) == sum(t["count"] for t in whole["topics"]) - counts[2]
    rec = open_recording(bad, "pepper")
    assert rec.meta.warnings[0] == w
    for args in (
        ["label", str(bad), "-o", str(tmp_path / "x.parquet")],
        ["fuse", str(bad), "-o", str(tmp_path / "f.parquet")],
        ["diff-control", str(bad)],
        ["view", str(bad), "-o", str(tmp_path / "v.rrd")],
    ):
        r = runner.invoke(app, args)
        assert r.exit_code in (0, 1), (args, r.output)
        assert w in " ".join(r.output.split()), (args, r.output)


def test_header_and_log_clocks_count_the_same_readable_messages(tmp_path: Path, chunked: Path) -> None:
    """Header stamps or log times, a topic's count is of what can be read (String topics have no header)."""
    with chunked.open("rb") as f:
        ci = make_reader(f).get_summary().chunk_indexes[1]
    bad = _flipped(chunked, tmp_path / "bad.mcap", _chunk_data_at(chunked.read_bytes(), ci.chunk_start_offset) + 100)
    header, publish = summarize(bad, time_source="header"), summarize(bad, time_source="publish")
    assert [t["count"] for t in header["topics"]] == [t["count"] for t in publish["topics"]]
    assert header["warnings"] == publish["warnings"] and len(header["warnings"]) == 1


def test_a_corrupt_chunk_of_a_file_without_summary_counts_its_messages_from_its_index(tmp_path: Path, chunked: Path) -> None:
    with chunked.open("rb") as f:
        summary = make_reader(f).get_summary()
    ci = summary.chunk_indexes[1]
    blob = bytearray(chunked.read_bytes())
    blob[_chunk_data_at(bytes(blob), ci.chunk_start_offset) + 500] ^= 0x10
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(bytes(blob[: summary.chunk_indexes[-1].chunk_start_offset + 100]))
    skipped, truncated = inspect(cut).warnings
    m = SKIPPED.match(skipped)
    assert m and int(m["at"]) == ci.chunk_start_offset and int(m["n"]) == _index_counts(chunked)[1]
    assert truncated.startswith(f"{cut} is truncated")


def test_a_corrupt_summary_is_not_trusted(tmp_path: Path, chunked: Path) -> None:
    """mcap's reader does not check the footer's summary CRC: a damaged schema there was used."""
    blob = chunked.read_bytes()
    (summary_start,) = struct.unpack_from("<Q", blob, len(blob) - 37 + 9)
    at = blob.index(b"float64", summary_start)  # inside a schema the summary repeats
    bad = _flipped(chunked, tmp_path / "summary.mcap", at, bit=0)
    rec, whole = open_recording(bad, "pepper"), open_recording(chunked, "pepper")
    assert rec.meta.warnings == [
        f"{bad}: its summary section (from byte {summary_start}) is corrupt (its CRC does not match its data); the file "
        f"was read record by record instead."
    ]
    for name, s in whole.streams.items():
        np.testing.assert_array_equal(rec.streams[name].values, s.values)


# ---------------------------------------------------------------------------- MCAP: cut files
def _recovered(path: Path) -> tuple[int, int]:
    (w,) = inspect(path).warnings
    m = re.search(r"recovered (\d+) complete messages from the first (\d+) bytes \((\d+\.\d)%\)", w)
    assert m, w
    size = path.stat().st_size
    assert m[3] == f"{100.0 * int(m[2]) / size:.1f}"
    return int(m[1]), int(m[2])


def test_a_cut_chunk_says_how_far_its_recovered_messages_reach(tmp_path: Path) -> None:
    """`head -c 90000` of the sample: its 1032 messages came from inside the chunk at byte 41."""
    cut = tmp_path / "t.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[:90_000])
    n, reach = _recovered(cut)
    assert n == len(list(messages(cut))) > 0
    assert 41 + 9 < reach <= 90_000
    again = tmp_path / "again.mcap"  # the first `reach` bytes hold them all; a piece less does not
    again.write_bytes(SAMPLE.read_bytes()[:reach])
    assert _recovered(again)[0] == n
    less = tmp_path / "less.mcap"
    less.write_bytes(SAMPLE.read_bytes()[: reach - 16_384])
    assert _recovered(less)[0] < n


def test_an_uncompressed_cut_chunk_reaches_to_its_last_complete_record(tmp_path: Path, readings: Readings) -> None:
    src = write_readings(tmp_path / "none.mcap", readings, compression="none")
    blob = src.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(blob[: len(blob) // 2])
    n, reach = _recovered(cut)
    on = tmp_path / "on.mcap"
    on.write_bytes(blob[:reach])
    off = tmp_path / "off.mcap"
    off.write_bytes(blob[: reach - 1])
    assert _recovered(on)[0] == n and _recovered(off)[0] == n - 1


def test_following_a_cut_file_reads_what_a_plain_read_does(tmp_path: Path) -> None:
    cut = tmp_path / "t.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[:90_000])
    plain = open_recording(cut, "pepper")
    followed = open_recording(cut, "pepper", follow=True, idle_s=0.3)
    assert plain.streams.keys() == followed.streams.keys()
    for name, s in plain.streams.items():
        assert len(s) > 0
        np.testing.assert_array_equal(followed.streams[name].t_ns, s.t_ns)
        np.testing.assert_array_equal(followed.streams[name].values, s.values)
    assert followed.annotations.labels == plain.annotations.labels


def test_following_skips_a_corrupt_chunk_with_the_plain_reads_warning(tmp_path: Path, chunked: Path) -> None:
    with chunked.open("rb") as f:
        ci = make_reader(f).get_summary().chunk_indexes[2]
    bad = _flipped(chunked, tmp_path / "bad.mcap", _chunk_data_at(chunked.read_bytes(), ci.chunk_start_offset) + 10)
    followed = open_recording(bad, "pepper", follow=True, idle_s=0.3)
    [w] = [w for w in followed.meta.warnings if "is corrupt" in w]
    m = SKIPPED.match(w)
    assert m and int(m["at"]) == ci.chunk_start_offset and int(m["n"]) == _index_counts(chunked)[2]
    plain = open_recording(bad, "pepper")
    for name, s in plain.streams.items():
        np.testing.assert_array_equal(followed.streams[name].t_ns, s.t_ns)


def test_diff_control_on_a_cut_file_shows_no_nan_confidence(tmp_path: Path) -> None:
    """The issue's `conf nan`: the physical check's deviation at the cut, where the classifier may
    have no window (NaN confidence, null in JSON), shows "n/a" in the table."""
    from proprio_logs.cli._common import out
    from proprio_logs.cli._diff_report import _print_deviations
    from proprio_logs.types import Deviation

    cut = tmp_path / "t.mcap"
    cut.write_bytes(SAMPLE.read_bytes()[:90_000])
    r = runner.invoke(app, ["diff-control", str(cut)], env={"COLUMNS": "200"})
    assert r.exit_code == 1, r.output
    assert not re.search(r"\bnan\b", r.stdout) and "is truncated" in r.output
    t0 = 10**18
    blind = Deviation(t0, t0 + 10**9, "forward", "backward", float("nan"), "interference")
    with out.capture() as shown:
        _print_deviations(cut, [blind], t0)
    assert re.search(r"│ forward\s+│ backward │\s+n/a │ interference │", shown.get()), shown.get()


def test_following_a_file_with_a_corrupt_chunk_skips_it_as_a_plain_read_does(tmp_path: Path, chunked: Path) -> None:
    """``--follow`` reads records in file order, as a file without summary is read: the damaged
    chunk is skipped with the warning and message count a plain read gives, the rest is read."""
    with chunked.open("rb") as f:
        ci = make_reader(f).get_summary().chunk_indexes[2]
    bad = _flipped(chunked, tmp_path / "bad.mcap", _chunk_data_at(chunked.read_bytes(), ci.chunk_start_offset) + 100)
    plain = open_recording(bad, "pepper")
    followed = open_recording(bad, "pepper", follow=Follow(idle_s=1.0))
    (w,) = [x for x in plain.meta.warnings if SKIPPED.match(x)]
    assert [x for x in followed.meta.warnings if SKIPPED.match(x)] == [w]
    for name, s in plain.streams.items():
        np.testing.assert_array_equal(followed.streams[name].t_ns, s.t_ns)
