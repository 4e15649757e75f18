"""Fleet fixtures: a small fleet of real recordings (copies of the shipped interference sample in
two robots' folders, a short rosbag2 bag written by the project's RecordingWriter, a corrupt
file) and the shipped model."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from proprio_logs.writers import RecordingWriter, to_builtin

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
MODEL = ROOT / "models" / "pepper.onnx"


def short_rosbag2(src: Path, dst: Path, seconds: float) -> Path:
    """The first ``seconds`` of ``src`` rewritten as a rosbag2 (sqlite3) bag, same stamps."""
    from rosbags.highlevel import AnyReader

    with AnyReader([src]) as reader, RecordingWriter(dst, format="rosbag2") as w:
        end = reader.start_time + int(seconds * 1e9)
        for conn, t, raw in reader.messages(stop=end):
            w.write(conn.topic, conn.msgtype, t, to_builtin(reader.deserialize(raw, conn.msgtype)))
    return dst


@pytest.fixture(scope="session")
def fleet_src(tmp_path_factory) -> Path:
    """``robotA/{r1,r2}.mcap``, ``robotB/run1`` (rosbag2 folder, 12 s), ``robotB/bad.mcap`` (corrupt)."""
    if not SAMPLE.exists() or not MODEL.exists():
        pytest.skip("sample_logs/pepper_interference.mcap or models/pepper.onnx not there")
    d = tmp_path_factory.mktemp("fleet_src")
    (d / "robotA").mkdir()
    (d / "robotB").mkdir()
    shutil.copy(SAMPLE, d / "robotA" / "r1.mcap")
    shutil.copy(SAMPLE, d / "robotA" / "r2.mcap")
    short_rosbag2(SAMPLE, d / "robotB" / "run1", 12.0)
    (d / "robotB" / "bad.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    return d


@pytest.fixture()
def fleet(fleet_src, tmp_path) -> Path:
    """A fresh copy of the fleet per test (tests touch and time its files)."""
    d = tmp_path / "fleet"
    shutil.copytree(fleet_src, d)
    return d
