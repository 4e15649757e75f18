"""RecordingWriter: every format is written by the real writer and read back by the real readers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from proprio_logs.errors import OutputError
from proprio_logs.writers import FORMATS, RecordingWriter

T0 = 1_700_000_000_000_000_000


def out_path(tmp_path: Path, fmt: str) -> Path:
    ext = ".bag" if fmt == "bag" else ("" if fmt.startswith("rosbag2") else ".mcap")
    return tmp_path / f"rec_{fmt}{ext}"


def write_sample(path: Path, fmt: str) -> None:
    with RecordingWriter(path, format=fmt) as w:
        for i in range(3):
            t = T0 + i * 20_000_000
            w.write("/joint_states", "sensor_msgs/msg/JointState", t,
                    {"name": ["a", "b"], "position": np.array([i, 2.0 * i])}, log_time_ns=t + 1000)
            w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": f"s{i}"})


def read_back(path: Path, fmt: str) -> list[tuple[str, int, object]]:
    """(topic, log_time, decoded) via mcap's support decoders or rosbags' AnyReader."""
    if fmt.startswith("mcap-"):
        import json

        from mcap.reader import make_reader
        from mcap_protobuf.decoder import DecoderFactory as Proto
        from mcap_ros1.decoder import DecoderFactory as Ros1
        from mcap_ros2.decoder import DecoderFactory as Ros2

        with path.open("rb") as f:
            r = make_reader(f, decoder_factories=[Ros1(), Ros2(), Proto()])
            if fmt == "mcap-json":
                return [(c.topic, m.log_time, json.loads(m.data)) for _, c, m in r.iter_messages()]
            return [(c.topic, m.log_time, d) for _, c, m, d in r.iter_decoded_messages()]
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as r:
        return [(c.topic, t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages()]


def get(obj: object, name: str) -> object:
    return obj[name] if isinstance(obj, dict) else getattr(obj, name)


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_format_reads_back(tmp_path: Path, fmt: str) -> None:
    path = out_path(tmp_path, fmt)
    write_sample(path, fmt)
    msgs = read_back(path, fmt)
    joints = [m for m in msgs if m[0] == "/joint_states"]
    labels = [get(m[2], "data") for m in msgs if m[0] == "/activity/commanded"]
    assert [m[1] for m in joints] == [T0 + i * 20_000_000 + 1000 for i in range(3)]
    assert [list(get(m[2], "position")) for m in joints] == [[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]]
    assert [list(get(m[2], "name")) for m in joints][0] == ["a", "b"]
    stamp = get(get(joints[1][2], "header"), "stamp")
    sec = get(stamp, "secs") if fmt == "mcap-ros1" else get(stamp, "sec")
    nsec = get(stamp, "nsecs") if fmt == "mcap-ros1" else get(stamp, "nanosec")
    assert int(sec) * 1_000_000_000 + int(nsec) == T0 + 20_000_000
    assert labels == ["s0", "s1", "s2"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temp files left behind"


@pytest.mark.parametrize("fmt", FORMATS)
def test_non_contiguous_arrays_are_written(tmp_path: Path, fmt: str) -> None:
    """Column slices and transposed arrays (strided views, no buffer of their own) write as their values."""
    values = np.arange(24.0).reshape(4, 6)
    cols = values[:, ::2]  # rows of 3, every other column
    turned = np.arange(12.0).reshape(3, 4).T  # rows of 3, strided
    assert not cols[0].flags.c_contiguous and not turned[0].flags.c_contiguous and not cols.flags.c_contiguous
    path = out_path(tmp_path, fmt)
    with RecordingWriter(path, format=fmt) as w:
        for i in range(4):
            w.write("/joint_states", "sensor_msgs/msg/JointState", T0 + i, {
                "name": ["a", "b", "c"], "position": cols[i], "velocity": turned[i]})
        w.write("/matrix", "std_msgs/msg/Float64MultiArray", T0, {"data": cols})
    msgs = read_back(path, fmt)
    joints = [m[2] for m in msgs if m[0] == "/joint_states"]
    assert [list(get(m, "position")) for m in joints] == cols.tolist()
    assert [list(get(m, "velocity")) for m in joints] == turned.tolist()
    assert [list(get(m[2], "data")) for m in msgs if m[0] == "/matrix"] == [cols.ravel().tolist()]


def test_error_inside_block_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    with pytest.raises(RuntimeError), RecordingWriter(path) as w:
        w.write("/s", "std_msgs/msg/String", T0, {"data": "a"})
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_refuses_an_input_and_unknown_fields(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    path.write_bytes(b"input")
    with pytest.raises(OutputError, match="is an input file; inputs are never overwritten"):
        RecordingWriter(path, inputs=[path])
    assert path.read_bytes() == b"input"
    with pytest.raises(OutputError, match=r"std_msgs/msg/String has no field\(s\) \['value'\]"), \
            RecordingWriter(tmp_path / "y.mcap") as w:
        w.write("/s", "std_msgs/msg/String", T0, {"value": "a"})
    with pytest.raises(OutputError, match="Unknown recording format 'csv'"):
        RecordingWriter(tmp_path / "z.mcap", format="csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap"]  # the refused writers staged nothing


def test_abort_and_a_second_close_leave_what_was_there(tmp_path: Path) -> None:
    path = tmp_path / "x.bag"
    write_sample(path, "bag")
    before = path.read_bytes()
    w = RecordingWriter(path, format="bag")
    w.write("/s", "std_msgs/msg/String", T0, {"data": "new"})
    w.abort()
    w.close()  # closed already: nothing more happens
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["x.bag"]
    with pytest.raises(OutputError, match="is closed"):
        w.write("/s", "std_msgs/msg/String", T0, {"data": "late"})


def test_custom_type_from_msg_text(tmp_path: Path) -> None:
    path = tmp_path / "c.mcap"
    with RecordingWriter(path, types={"my_msgs/msg/Motor": "float64[] current\nstring label\n"}) as w:
        w.write("/motor", "my_msgs/msg/Motor", T0, {"current": [0.5, 1.5], "label": "m"})
    msgs = read_back(path, "mcap-ros2")
    assert list(get(msgs[0][2], "current")) == [0.5, 1.5]
