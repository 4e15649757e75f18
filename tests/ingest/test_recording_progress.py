"""``open_recording(progress=...)``: decoded-message counts for a progress bar, with the total
taken from the file's own index where it has one."""

from __future__ import annotations

from pathlib import Path

import pytest

from proprio_logs.ingest import open_recording
from proprio_logs.ingest import recording as recording_mod

from ._gen import ext_for, make_readings, write_readings


@pytest.mark.parametrize("fmt", ["mcap-ros2", "bag", "rosbag2"])
def test_progress_counts_the_profile_topics_against_the_index_total(tmp_path: Path, fmt: str, monkeypatch) -> None:
    monkeypatch.setattr(recording_mod, "PROGRESS_EVERY", 50)
    r = make_readings(2.0)
    path = write_readings(tmp_path / f"p{ext_for(fmt)}", r, fmt)
    calls: list[tuple[int, int | None]] = []
    rec = open_recording(path, "pepper", progress=lambda done, total: calls.append((done, total)))
    # joints + currents (one message each per joint reading), IMU, annotations
    expected = 2 * len(r.joint_t) + len(r.imu_t) + len(r.labels_t)
    assert len(rec.streams["joint"]) == len(r.joint_t)
    assert calls[-1] == (expected, expected)
    done = [d for d, _ in calls[:-1]]  # reported per batch, once PROGRESS_EVERY more are done
    assert done and all(b - a >= 50 for a, b in zip([0, *done], done)) and done[-1] <= expected
    assert all(t == expected for _, t in calls[:-1])  # the index knew the total up front


def test_a_file_without_an_index_reports_no_total(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(recording_mod, "PROGRESS_EVERY", 50)
    path = write_readings(tmp_path / "p.mcap", make_readings(2.0), chunk_size=4096, compression="none")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size * 2 // 3])  # a robot that lost power
    calls: list[tuple[int, int | None]] = []
    open_recording(cut, "pepper", progress=lambda done, total: calls.append((done, total)))
    assert calls and all(t is None for _, t in calls[:-1]) and calls[-1][0] == calls[-1][1] > 0
