"""The same readings through every writer format read back to identical arrays."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from proprio_logs.ingest import inspect, messages, open_recording, read_labels
from proprio_logs.types import TimeSource
from proprio_logs.writers import FORMATS

from ._gen import LOG_DELAY, Readings, ext_for, write_readings


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_format_reads_back_identical(tmp_path: Path, readings: Readings, fmt: str) -> None:
    path = write_readings(tmp_path / f"rec{ext_for(fmt)}", readings, fmt)
    rec = open_recording(path)  # the pepper profile is matched from the topics
    assert rec.meta.format == fmt
    assert rec.meta.warnings == []
    joint, imu, current = rec.streams["joint"], rec.streams["imu"], rec.streams["current"]
    np.testing.assert_array_equal(joint.t_ns, readings.joint_t)
    np.testing.assert_array_equal(joint.values, readings.joint)
    np.testing.assert_array_equal(current.values, readings.current)
    np.testing.assert_array_equal(imu.t_ns, readings.imu_t)
    assert imu.fields[:3] == ("angular_velocity.x", "angular_velocity.y", "angular_velocity.z")
    np.testing.assert_array_equal(imu.values, readings.imu)
    np.testing.assert_array_equal(rec.annotations.t_ns, readings.labels_t + LOG_DELAY)  # String: log time
    assert rec.annotations.labels == readings.labels
    info = inspect(path).topics
    assert info["/joint_states"].count == len(readings.joint_t)
    assert info["/imu/base"].rate_hz == pytest.approx(10.0)
    assert info["/imu/base"].max_gap_ns == 100_000_000


def test_time_sources(pepper_mcap: Path, readings: Readings) -> None:
    log = open_recording(pepper_mcap, "pepper", time_source="log").streams["joint"]
    np.testing.assert_array_equal(log.t_ns, readings.joint_t + LOG_DELAY)
    pub = open_recording(pepper_mcap, "pepper", time_source=TimeSource.publish).streams["joint"]
    np.testing.assert_array_equal(pub.t_ns, readings.joint_t)


def test_messages_are_in_log_time_order_with_raw_bytes(pepper_mcap: Path, readings: Readings) -> None:
    msgs = list(messages(pepper_mcap))
    assert len(msgs) == 2 * len(readings.joint_t) + len(readings.imu_t) + len(readings.labels)
    times = [m.log_time_ns for m in msgs]
    assert times == sorted(times)
    first = next(m for m in msgs if m.topic == "/activity/commanded")
    assert (first.schema_name, first.encoding) == ("std_msgs/msg/String", "cdr")
    assert first.data[4:].startswith(b"\x09\x00\x00\x00standing")  # CDR header, then the string
    labels = read_labels(pepper_mcap, "/activity/commanded")
    assert labels.labels == readings.labels
