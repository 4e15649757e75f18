"""`proprio-logs label -o` labelled copies of the shipped interference sample (ROS 2 MCAP) and of
it rewritten as a ROS 1 bag and a rosbag2 bag, with the shipped model, read back by third-party
readers."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.export.activity_channels import DEVIATION_TOPIC, PREDICTED_TOPIC, PROBABILITIES_TOPIC
from proprio_logs.ingest import read_labels
from proprio_logs.writers import RecordingWriter, to_builtin

from ._interop import check_mcap_conformance, decode_anyreader, decode_ros1, decode_ros2, mcap_records

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
PULLED_S = (10.26, 13.68)  # the person drags the base backwards (sample_logs/README.md)

pytestmark = pytest.mark.slow

runner = CliRunner()


@pytest.fixture(scope="module")
def sample() -> Path:
    if not SAMPLE.exists() or not (ROOT / "models" / "pepper.onnx").exists():
        pytest.skip("sample_logs/pepper_interference.mcap or models/pepper.onnx not there")
    return SAMPLE


def _label(src: Path, out: Path) -> None:
    r = runner.invoke(app, ["label", str(src), "-o", str(out)])
    assert r.exit_code == 0, r.output


def _interference_seen(states: list[tuple[int, str]], start_ns: int) -> bool:
    """Some interference state overlaps the drag."""
    spans = [(t, states[k + 1][0] if k + 1 < len(states) else t, s) for k, (t, s) in enumerate(states)]
    lo, hi = (start_ns + int(x * 1e9) for x in PULLED_S)
    return any(s == "interference" and a < hi and b > lo for a, b, s in spans)


def test_label_ros2_sample_to_mcap(sample: Path, tmp_path: Path) -> None:
    out = tmp_path / "labelled.mcap"
    _label(sample, out)
    counts = check_mcap_conformance(out)
    assert mcap_records(out) == mcap_records(sample)
    ros2 = decode_ros2(out)
    assert {k: len(v) for k, v in ros2.items()} == counts
    assert {k: len(v) for k, v in decode_anyreader(out).items()} == counts
    assert counts[PREDICTED_TOPIC] == counts[PROBABILITIES_TOPIC] > 150
    assert {m.data for m in ros2[PREDICTED_TOPIC]} <= {"standing", "forward", "backward", "unknown",
                                                       "left", "right", "rotate_cw", "rotate_ccw"}
    dev = read_labels(out, DEVIATION_TOPIC, time_source="log")
    start = min(read_labels(sample, "/activity/commanded", time_source="log").t_ns[0], dev.t_ns[0])
    assert _interference_seen(list(zip(dev.t_ns.tolist(), dev.labels)), int(start)), dev


def _as_bag(src: Path, dst: Path, fmt: str = "bag") -> Path:
    """The sample rewritten as a bag by the project's writer (same readings, same stamps)."""
    from rosbags.highlevel import AnyReader

    with AnyReader([src]) as reader, RecordingWriter(dst, format=fmt) as w:
        for conn, t, raw in reader.messages():
            w.write(conn.topic, conn.msgtype, t, to_builtin(reader.deserialize(raw, conn.msgtype)))
    return dst


def test_label_ros1_bag_to_mcap_and_to_bag(sample: Path, tmp_path: Path) -> None:
    bag = _as_bag(sample, tmp_path / "interference.bag")
    _label(bag, tmp_path / "labelled.mcap")
    counts = check_mcap_conformance(tmp_path / "labelled.mcap")
    ros1 = decode_ros1(tmp_path / "labelled.mcap")
    assert {k: len(v) for k, v in ros1.items()} == counts
    assert {"interference"} <= {m.data for m in ros1[DEVIATION_TOPIC]}
    _label(bag, tmp_path / "labelled.bag")
    again = decode_anyreader(tmp_path / "labelled.bag")
    assert {k: len(v) for k, v in again.items()} == counts
    assert [m.data for m in again[PREDICTED_TOPIC]] == [m.data for m in ros1[PREDICTED_TOPIC]]
    r = runner.invoke(app, ["label", str(bag), "-o", str(tmp_path / "rosbag2_out")])
    assert r.exit_code == 2 and "which is a ROS 1 bag; its labels can be written as .mcap, .bag" in r.output
    assert not (tmp_path / "rosbag2_out").exists()


def test_label_rosbag2_to_mcap_and_to_rosbag2(sample: Path, tmp_path: Path) -> None:
    bag = _as_bag(sample, tmp_path / "interference", "rosbag2")
    _label(bag, tmp_path / "labelled.mcap")
    counts = check_mcap_conformance(tmp_path / "labelled.mcap")
    assert {k: len(v) for k, v in decode_ros2(tmp_path / "labelled.mcap").items()} == counts
    assert {k: len(v) for k, v in decode_anyreader(tmp_path / "labelled.mcap").items()} == counts
    _label(bag, tmp_path / "labelled_rosbag2")
    again = decode_anyreader(tmp_path / "labelled_rosbag2")
    assert {k: len(v) for k, v in again.items()} == counts
    assert {"interference"} <= {m.data for m in again[DEVIATION_TOPIC]}
    r = runner.invoke(app, ["label", str(bag), "-o", str(tmp_path / "x.bag")])
    assert r.exit_code == 2 and "which is a rosbag2 bag; its labels can be written as .mcap, a rosbag2 folder" in r.output
