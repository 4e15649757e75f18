"""A recording cut short (power loss: no summary, no footer) keeps every complete message."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from proprio_logs.ingest import inspect, messages, open_recording

from .._gen import Readings, write_readings


@pytest.fixture(scope="module")
def plain_mcap(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> Path:
    """Uncompressed 4 kB chunks: each message's bytes can be found in the file."""
    return write_readings(tmp_path_factory.mktemp("cut") / "plain.mcap", readings, chunk_size=4096, compression="none")


def cut_copy(src: Path, dst: Path, n: int) -> Path:
    dst.write_bytes(src.read_bytes()[:n])
    return dst


@pytest.mark.parametrize("fraction", [0.05, 0.31, 0.5, 0.77, 0.97])
def test_uncompressed_cut_recovers_every_complete_message(tmp_path: Path, plain_mcap: Path, fraction: float) -> None:
    blob = plain_mcap.read_bytes()
    full = list(messages(plain_mcap))
    ends, pos = [], 0
    for m in full:  # written in time order, so file order is log-time order
        pos = blob.index(m.data, pos) + len(m.data)
        ends.append(pos)
    cut = int(len(blob) * fraction)
    expected = [m for m, end in zip(full, ends) if end <= cut]
    path = cut_copy(plain_mcap, tmp_path / "cut.mcap", cut)
    got = list(messages(path))
    assert got == expected
    meta = inspect(path)
    assert sum(t.count for t in meta.topics.values()) == len(expected)
    assert len(meta.warnings) == 1
    assert meta.warnings[0].startswith(f"{path} is truncated (no summary or footer; it ends inside the record at byte ")
    assert f"of {cut}): recovered {len(expected)} complete messages from the first " in meta.warnings[0]


def test_cut_in_summary_keeps_all_messages(tmp_path: Path, pepper_mcap: Path) -> None:
    full = list(messages(pepper_mcap))
    path = cut_copy(pepper_mcap, tmp_path / "cut.mcap", pepper_mcap.stat().st_size - 30)
    assert list(messages(path)) == full
    assert "is truncated" in inspect(path).warnings[0]


@pytest.mark.parametrize(("compression", "fraction"), [("zstd", 0.2), ("zstd", 0.6), ("zstd", 0.9), ("lz4", 0.5)])
def test_compressed_cut_recovers_a_prefix_and_decodes(
    tmp_path: Path, readings: Readings, compression: str, fraction: float
) -> None:
    src = write_readings(tmp_path / "z.mcap", readings, chunk_size=16384, compression=compression)
    in_file_order = list(messages(src))  # written in time order: file order is log-time order
    path = cut_copy(src, tmp_path / "cut.mcap", int(src.stat().st_size * fraction))
    got = list(messages(path))
    assert 0 < len(got) < len(in_file_order)
    # what comes back is exactly the start of the recording (written in time order)
    assert got == in_file_order[: len(got)]
    rec = open_recording(path, "pepper")
    joint = rec.streams["joint"]
    np.testing.assert_array_equal(joint.values, readings.joint[: len(joint)])
    assert any("is truncated" in w for w in rec.meta.warnings)


def test_zstd_cut_inside_a_chunk_keeps_its_decompressible_prefix(tmp_path: Path) -> None:
    from .._gen import make_readings

    src = write_readings(tmp_path / "big.mcap", make_readings(30.0), chunk_size=1024 * 1024)
    size = src.stat().st_size
    cut = cut_copy(src, tmp_path / "cut.mcap", int(size * 0.8))
    record_start = int(inspect(cut).warnings[0].split("inside the record at byte ")[1].split()[0])
    at_chunk_start = cut_copy(src, tmp_path / "start.mcap", record_start)
    n_complete_chunks = len(list(messages(at_chunk_start)))
    got = list(messages(cut))
    assert len(got) > n_complete_chunks + 100  # zstd blocks of the cut chunk were decompressed
    assert got == list(messages(src))[: len(got)]
