"""Labelled copies of every input format, read back by third-party readers (mcap with CRCs,
mcap_ros2, mcap_ros1, rosbags AnyReader) and by proprio-logs' own read_labels."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.export.activity_channels import (
    DEVIATION_TOPIC,
    PREDICTED_TOPIC,
    PROBABILITIES_TOPIC,
    deviation_states,
)
from proprio_logs.export.annotated import write_annotated
from proprio_logs.ingest import read_labels

from ._interop import (
    STEP,
    T0,
    N,
    check_mcap_conformance,
    decode_anyreader,
    decode_json,
    decode_ros1,
    decode_ros2,
    deviations,
    mcap_records,
    predictions,
    write_mcap_with_extras,
    write_recording,
)

ADDED = {PREDICTED_TOPIC: N, PROBABILITIES_TOPIC: N, DEVIATION_TOPIC: 6}
INPUT = {"/activity/commanded": N, "/joint_states": N}
DEVIATION_STATES = [
    (T0, "none"), (T0 + 12 * STEP, "ignored-command"), (T0 + 15 * STEP, "none"),
    (T0 + 15 * STEP + 50_000_000, "interference"), (T0 + 22 * STEP, "none"), (T0 + 29 * STEP, "none"),
]


@pytest.fixture()
def pred():
    return predictions()


def _check_added_ros(topics: dict[str, list], pred) -> None:
    """The three channels as ROS messages (mcap_ros1/mcap_ros2/rosbags objects alike)."""
    assert [m.data for m in topics[PREDICTED_TOPIC]] == pred.predicted.tolist()
    probs = topics[PROBABILITIES_TOPIC]
    (dim,) = probs[0].layout.dim
    assert (dim.label, dim.size, dim.stride) == ("standing,forward,backward", 3, 3)
    got = np.array([list(m.data) for m in probs], dtype=np.float32)
    np.testing.assert_array_equal(got, pred.proba)  # NaN rows where invalid
    assert [m.data for m in topics[DEVIATION_TOPIC]] == [s for _, s in DEVIATION_STATES]


# ---------------------------------------------------------------------------- MCAP inputs
def test_ros2_mcap_copy_decodes_everywhere_and_keeps_every_record(tmp_path: Path, pred) -> None:
    src = write_mcap_with_extras(tmp_path / "rec.mcap")
    before = src.read_bytes()
    out = write_annotated(src, tmp_path / "rec.labels.mcap", pred, deviations())
    assert src.read_bytes() == before
    assert check_mcap_conformance(out) == {**ADDED, "/activity/commanded": N}
    assert mcap_records(out) == mcap_records(src)  # schemas, channels, messages, attachments, metadata
    assert mcap_records(out)["attachments"] and mcap_records(out)["metadata"]
    ros2 = decode_ros2(out)
    _check_added_ros(ros2, pred)
    rosbags = decode_anyreader(out)
    assert {k: len(v) for k, v in rosbags.items()} == {**ADDED, "/activity/commanded": N}
    _check_added_ros(rosbags, pred)


@pytest.mark.parametrize("fmt", ["mcap-ros2", "mcap-ros1", "mcap-json"])
def test_mcap_copy_keeps_the_input_encoding(tmp_path: Path, pred, fmt: str) -> None:
    src = write_recording(tmp_path / "rec.mcap", fmt)
    out = write_annotated(src, tmp_path / "out.mcap", pred, deviations())
    assert check_mcap_conformance(out) == {**ADDED, **INPUT}
    assert mcap_records(out) == mcap_records(src)
    if fmt == "mcap-ros2":
        _check_added_ros(decode_ros2(out), pred)
        assert {k: len(v) for k, v in decode_anyreader(out).items()} == {**ADDED, **INPUT}
    elif fmt == "mcap-ros1":
        assert mcap_records(out)["profile"] == "ros1"
        _check_added_ros(decode_ros1(out), pred)
    else:
        msgs = decode_json(out)
        assert {k: len(v) for k, v in msgs.items()} == {**ADDED, **INPUT}
        first, last = msgs[PREDICTED_TOPIC][0], msgs[PREDICTED_TOPIC][-1]
        assert first["data"] == "unknown" and first["confidence"] is None and first["valid"] is False
        assert last["data"] == "forward" and last["probabilities"]["forward"] == pytest.approx(0.9)
        probs = msgs[PROBABILITIES_TOPIC]
        assert probs[0]["data"] == [None, None, None] and probs[5]["data"] == pytest.approx([0.9, 0.05, 0.05])
        assert [m["data"] for m in msgs[DEVIATION_TOPIC]] == [s for _, s in DEVIATION_STATES]
    ann = read_labels(out, PREDICTED_TOPIC)
    assert list(ann.labels) == pred.predicted.tolist() and ann.t_ns.tolist() == pred.t_ns.tolist()


def test_labelling_a_labelled_copy_replaces_the_channels(tmp_path: Path, pred) -> None:
    src = write_recording(tmp_path / "rec.mcap", "mcap-ros2")
    once = write_annotated(src, tmp_path / "once.mcap", pred, deviations())
    twice = write_annotated(once, tmp_path / "twice.mcap", pred, None)
    counts = check_mcap_conformance(twice)
    assert counts == {PREDICTED_TOPIC: N, PROBABILITIES_TOPIC: N, **INPUT}  # no deviations given: no channel
    assert mcap_records(twice) == mcap_records(src)


# ---------------------------------------------------------------------------- bag inputs
@pytest.mark.parametrize(("fmt", "name"), [("bag", "rec.bag"), ("rosbag2", "rec"), ("rosbag2-mcap", "recm")])
def test_bag_to_mcap_has_the_bag_encoding(tmp_path: Path, pred, fmt: str, name: str) -> None:
    src = write_recording(tmp_path / name, fmt)
    out = write_annotated(src, tmp_path / "out.mcap", pred, deviations())
    assert check_mcap_conformance(out) == {**ADDED, **INPUT}
    records = mcap_records(out)
    raw_in = Counter((c.topic, t, bytes(d)) for c, t, d in _raw(src))
    copied: Counter = Counter()
    for (topic, log_time, _, _, data), k in records["messages"].items():
        copied[(topic, log_time, data)] += k
    assert copied == raw_in
    if fmt == "bag":
        assert records["profile"] == "ros1"
        assert {c[1] for c in records["channels"]} == {"ros1"}
        assert ("std_msgs/String", "ros1msg", b"string data\n") in records["schemas"]
        decoded = decode_ros1(out)
    else:
        assert records["profile"] == "ros2"
        assert {c[1] for c in records["channels"]} == {"cdr"}
        assert all("offered_qos_profiles" in dict(c[2]) for c in records["channels"])
        decoded = decode_ros2(out)
        assert {k: len(v) for k, v in decode_anyreader(out).items()} == {**ADDED, **INPUT}
    assert {k: len(v) for k, v in decoded.items()} == {**ADDED, **INPUT}
    assert decoded["/joint_states"][3].position[0] == pytest.approx(0.3)
    _check_added_ros(decoded, pred)


@pytest.mark.parametrize(("fmt", "name", "out_name"), [
    ("bag", "rec.bag", "out.bag"), ("rosbag2", "rec", "out"), ("rosbag2-mcap", "recm", "outm"),
])
def test_bag_to_bag_of_the_same_format(tmp_path: Path, pred, fmt: str, name: str, out_name: str) -> None:
    src = write_recording(tmp_path / name, fmt)
    out = write_annotated(src, tmp_path / out_name, pred, deviations())
    decoded = decode_anyreader(out)
    assert {k: len(v) for k, v in decoded.items()} == {**ADDED, **INPUT}
    _check_added_ros(decoded, pred)
    assert Counter((c.topic, t, bytes(d)) for c, t, d in _raw(out) if c.topic in INPUT) == Counter(
        (c.topic, t, bytes(d)) for c, t, d in _raw(src)
    )
    assert _connections(out) >= _connections(src)  # type, definition and hash of every input connection kept
    if fmt != "bag":
        storage = "mcap" if fmt == "rosbag2-mcap" else "sqlite3"
        assert f"storage_identifier: {storage}" in (out / "metadata.yaml").read_text()
    assert list(read_labels(out, PREDICTED_TOPIC).labels) == pred.predicted.tolist()
    with pytest.raises(OutputError, match="exists; pass --force"):
        write_annotated(src, out, pred)
    write_annotated(src, out, pred, force=True)
    assert DEVIATION_TOPIC not in decode_anyreader(out)


def _raw(path: Path):
    from rosbags.rosbag1 import Reader as Reader1
    from rosbags.rosbag2 import Reader as Reader2

    with (Reader1(path) if path.suffix == ".bag" else Reader2(path)) as reader:
        yield from reader.messages()


def _connections(path: Path) -> set[tuple[str, str, str, str]]:
    from rosbags.rosbag1 import Reader as Reader1
    from rosbags.rosbag2 import Reader as Reader2

    with (Reader1(path) if path.suffix == ".bag" else Reader2(path)) as reader:
        return {(c.topic, c.msgtype, c.msgdef.data, c.digest) for c in reader.connections}


# ---------------------------------------------------------------------------- errors and states
def test_unsupported_pairs_name_the_outputs_that_work(tmp_path: Path, pred) -> None:
    mcap = write_recording(tmp_path / "rec.mcap", "mcap-ros2")
    bag = write_recording(tmp_path / "rec.bag", "bag")
    with pytest.raises(OutputError, match=r"which is an MCAP file; its labels can be written as \.mcap, \.parquet, \.csv"):
        write_annotated(mcap, tmp_path / "o.bag", pred)
    with pytest.raises(OutputError, match=r"which is a ROS 1 bag; its labels can be written as \.mcap, \.bag, \.parquet"):
        write_annotated(bag, tmp_path / "rosbag2_out", pred)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n not really")
    with pytest.raises(RecordingError, match=r"Cannot copy .*junk.mcap as MCAP"):
        write_annotated(junk, tmp_path / "o.mcap", pred)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.mcap", "rec.bag", "rec.mcap"]


def test_deviation_states_are_a_step_function_with_none_between_segments() -> None:
    t = T0 + np.arange(N, dtype=np.int64) * STEP
    assert deviation_states(t, deviations()) == DEVIATION_STATES
    assert deviation_states(t, []) == [(T0, "none"), (T0 + 29 * STEP, "none")]
    from proprio_logs.types import Deviation

    at_start = [Deviation(T0, T0 + 3 * STEP, "forward", "standing", 1.0, "stalled"),
                Deviation(T0 + 3 * STEP, T0 + 40 * STEP, "forward", "backward", 1.0, "interference")]
    assert deviation_states(t, at_start) == [(T0, "stalled"), (T0 + 3 * STEP, "interference"), (T0 + 40 * STEP, "none")]
