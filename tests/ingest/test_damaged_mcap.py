"""Damaged MCAPs get an honest answer: a corrupt chunk is skipped with a warning, garbage is an
error (not a "truncated" file), size fields cannot take the memory, and a seeded fuzz run over
every reader finds no traceback."""

from __future__ import annotations

import importlib.util
import io
import os
import re
import struct
import tracemalloc
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import RecordingError
from proprio_logs.ingest import inspect, open_recording

from ._gen import make_readings, write_readings

ROOT = Path(__file__).parents[2]


def _chunks(path: Path) -> list:
    with path.open("rb") as f:
        return make_reader(f).get_summary().chunk_indexes


@pytest.fixture(scope="module")
def zstd_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Several zstd chunks (the writers' default compression)."""
    return write_readings(tmp_path_factory.mktemp("z") / "z.mcap", make_readings(4.0), chunk_size=16_384)


def test_random_bytes_after_the_magic_are_corrupt_not_truncated(tmp_path: Path) -> None:
    p = tmp_path / "rand.mcap"
    p.write_bytes(b"\x89MCAP0\r\n" + bytes(range(7, 256)) * 20)
    with pytest.raises(RecordingError, match=r"rand\.mcap is corrupt: the MCAP magic bytes are followed by no Header "
                                             r"record \(opcode 0x07 at byte 8\), so nothing in it can be trusted"):
        inspect(p)
    b = io.BytesIO()
    Writer(b).start()
    q = tmp_path / "hdr.mcap"
    q.write_bytes(b.getvalue() + b"\x77" + b"\xee" * 3000)
    with pytest.raises(RecordingError, match=r"hdr\.mcap is corrupt: after byte \d+ comes no MCAP record \(opcode "
                                             r"0x77, length \d+\) and nothing before it holds a message"):
        open_recording(q, "pepper")
    r = CliRunner().invoke(app, ["info", str(q)])
    assert r.exit_code == 2 and "bug" not in r.output and r.output.count("\n") == 1


@pytest.mark.parametrize("damage", ["zstd data", "crc", "huge size"])
def test_a_damaged_zstd_chunk_is_skipped_and_the_rest_read(tmp_path: Path, zstd_file: Path, damage: str) -> None:
    chunks = _chunks(zstd_file)
    assert len(chunks) > 3
    ci = chunks[2]
    blob = bytearray(zstd_file.read_bytes())
    body = ci.chunk_start_offset + 9
    if damage == "zstd data":
        (clen,) = struct.unpack_from("<I", blob, body + 28)
        data_at = body + 32 + clen + 8
        blob[data_at + 10 : data_at + 60] = os.urandom(50)
    elif damage == "crc":
        struct.pack_into("<I", blob, body + 24, (struct.unpack_from("<I", blob, body + 24)[0] + 1) % 2**32)
    else:
        struct.pack_into("<Q", blob, body + 16, 100 * 10**9)  # decompresses to 100 GB, it says
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(blob))
    tracemalloc.start()
    rec = open_recording(bad, "pepper")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50_000_000
    whole = open_recording(zstd_file, "pepper")
    [w] = [w for w in rec.meta.warnings if "is corrupt" in w]
    assert re.search(rf"bad\.mcap: the chunk at byte {ci.chunk_start_offset} \(log time [\d.]+-[\d.]+ s\) is corrupt "
                     r"\(.+\); skipped it and its \d+ messages; the rest of the file was read\.$", w)
    if damage == "huge size":
        assert "claims to decompress to 100000000000 bytes" in w
    lost = sum(len(whole.streams[k]) - len(s) for k, s in rec.streams.items())
    assert 0 < lost <= int(re.search(r"its (\d+) messages", w).group(1))
    r = CliRunner().invoke(app, ["label", str(bad), "-o", str(tmp_path / "x.labels.parquet")])
    assert r.exit_code == 0, r.output
    assert "is corrupt" in r.output and (tmp_path / "x.labels.parquet").exists()


def test_every_chunk_damaged_leaves_nothing_silently(tmp_path: Path, zstd_file: Path) -> None:
    blob = bytearray(zstd_file.read_bytes())
    for ci in _chunks(zstd_file):
        struct.pack_into("<I", blob, ci.chunk_start_offset + 9 + 24, 1)  # every CRC wrong
    bad = tmp_path / "allbad.mcap"
    bad.write_bytes(bytes(blob))
    rec = open_recording(bad, "pepper")
    assert all(len(s) == 0 for s in rec.streams.values())
    assert sum("is corrupt" in w for w in rec.meta.warnings) == len(_chunks(zstd_file))
    assert sum("has no messages" in w for w in rec.meta.warnings) == len(rec.streams)


def test_error_text_with_brackets_prints_as_one_line(tmp_path: Path) -> None:
    """Third-party text in an error (a schema dump, a ``[/imu]``) is no rich markup, no second line."""
    from proprio_logs.cli._common import one_line

    assert one_line(RecordingError("bad [/imu] and\nmore")) == "bad \\[/imu] and more"


def _fuzz_module():
    spec = importlib.util.spec_from_file_location("proprio_fuzz", ROOT / "tools" / "fuzz.py")
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def test_seeded_fuzz_of_every_reader_finds_no_bug(tmp_path: Path) -> None:
    """tools/fuzz.py's mutations (truncation, flips, swaps, huge lengths, duplicated slices) on a
    recording in every format, the samples and the real bags, and its campaign (hostile schemas,
    profile values, model metadata): every answer is honest, no mutant's code runs, nothing is
    left in the temporary folder."""
    fuzz = _fuzz_module()
    seeds = fuzz.default_seeds(tmp_path)
    bugs: list[str] = []
    outcomes = fuzz.run(seeds, count=8 * len(seeds), seed=1234,
                        on_result=lambda s, k, o, d: bugs.append(f"{s.name} {k}: {d}") if o == "bug" else None)
    assert bugs == []
    assert sum(n for (k, o), n in outcomes.items() if o == "ok") > 0
    assert sum(n for (k, o), n in outcomes.items() if o == "error") > 0
    assert {k for k, _ in outcomes} == set(fuzz.KINDS)


def test_limits_a_huge_length_field_and_a_deeply_nested_schema(tmp_path: Path) -> None:
    """Each stops with one clear error, in bounded time and memory (mcap's record-size guard is
    the file's size; the decoders' recursion is Python's)."""
    from proprio_logs.profiles import parse_profile

    b = io.BytesIO()
    w = Writer(b)
    w.start("ros2", "test")
    w.finish()
    head = b.getvalue()[: 8 + 9 + 16]  # magic and the Header record (profile "ros2", library "test")
    assert head[8] == 0x01
    huge = tmp_path / "huge.mcap"
    huge.write_bytes(head + b"\x05" + (1 << 60).to_bytes(8, "little") + b"\x00" * 64)
    tracemalloc.start()
    with pytest.raises(RecordingError, match=r"huge\.mcap is corrupt: after byte 33 comes no MCAP record \(opcode "
                                             r"0x05, length 1152921504606846976\)"):
        open_recording(huge, "pepper")
    assert tracemalloc.get_traced_memory()[1] < 20_000_000
    tracemalloc.stop()

    n = 20_000  # ~2 MB of message definitions, each type holding the next
    text = "pkg/T0 next\n" + "".join(f"{'=' * 80}\nMSG: pkg/T{i}\npkg/T{i + 1} next\n" for i in range(n))
    text += f"{'=' * 80}\nMSG: pkg/T{n}\nfloat64 x\n"
    deep = tmp_path / "deep.mcap"
    with deep.open("wb") as f:
        w = Writer(f)
        w.start("ros2", "test")
        cid = w.register_channel("/j", "cdr", w.register_schema("pkg/Top", "ros2msg", text.encode()))
        w.add_message(cid, 1, b"\x00\x01\x00\x00" + b"\x00" * 16, 1)
        w.finish()
    prof = parse_profile({"name": "t", "rate_hz": 10, "classes": ["a", "b"],
                          "sensors": [{"name": "s", "kind": "fields", "topic": "/j", "paths": ["next.x"]}]})
    with pytest.raises(RecordingError, match=r"deep\.mcap is corrupt or mislabelled: a message on /j .* "
                                             r"\(RecursionError: maximum recursion depth exceeded"):
        open_recording(deep, prof)
