"""Predictions tables (.parquet/.csv) and the MCAP copy with an /activity/predicted channel."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.export.bagwriter import RecordingWriter
from proprio_logs.export.mcap_annotate import PREDICTED_TOPIC, copy_with_predictions
from proprio_logs.export.tables import read_predictions, write_predictions

from ._synth import T0, make_predictions


@pytest.fixture()
def pred():
    return make_predictions([("standing", 1), ("forward", 2)], [("standing", 1.2), ("forward", 1.8)], invalid=(0, 1))


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_table_round_trip(tmp_path: Path, pred, suffix: str) -> None:
    out = write_predictions(pred, tmp_path / f"x.labels{suffix}")
    back = read_predictions(out)
    assert back.classes == pred.classes
    np.testing.assert_array_equal(back.t_ns, pred.t_ns)
    np.testing.assert_allclose(back.proba, pred.proba, equal_nan=True)
    assert back.valid.tolist() == pred.valid.tolist()
    assert back.commanded == pred.commanded
    assert list(back.predicted[:2]) == ["unknown", "unknown"]
    assert list(back.predicted) == list(pred.predicted)
    if suffix == ".parquet":
        assert back.model == "synthetic"


def test_table_refuses_existing_input_and_bad_extension(tmp_path: Path, pred) -> None:
    out = write_predictions(pred, tmp_path / "a.parquet")
    with pytest.raises(OutputError, match=r"exists; pass --force to replace it"):
        write_predictions(pred, out)
    write_predictions(pred, out, force=True)
    with pytest.raises(OutputError, match=r"is an input file; inputs are never overwritten"):
        write_predictions(pred, out, inputs=[out], force=True)
    with pytest.raises(OutputError, match=r"has extension '.txt'; expected one of .parquet, .csv"):
        write_predictions(pred, tmp_path / "a.txt")


def _small_mcap(path: Path, n: int = 30) -> Path:
    with RecordingWriter(path) as w:
        for i in range(n):
            t = T0 + i * 100_000_000
            w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": "forward"})
            w.write("/joint_states", "sensor_msgs/msg/JointState", t + 5_000_000, {
                "header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": ""},
                "name": ["HeadYaw"], "position": [0.1 * i], "velocity": [], "effort": [],
            })
    return path


def test_mcap_copy_adds_channel_and_keeps_everything(tmp_path: Path, pred) -> None:
    src = _small_mcap(tmp_path / "rec.mcap")
    before = src.read_bytes()
    dst = copy_with_predictions(src, tmp_path / "rec.labels.mcap", pred)
    assert src.read_bytes() == before
    with open(src, "rb") as f:
        orig = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages(log_time_order=True)]
    with open(dst, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        got = [(s.name if s else None, c.topic, m.log_time, m.data) for s, c, m in reader.iter_messages(log_time_order=True)]
    copied = [(t, lt, d) for _, t, lt, d in got if t != PREDICTED_TOPIC]
    assert sorted(copied) == sorted(orig)
    preds = [(s, lt, json.loads(d)) for s, t, lt, d in got if t == PREDICTED_TOPIC]
    assert len(preds) == len(pred)
    assert all(s == "proprio_logs.PredictedActivity" for s, _, _ in preds)
    assert [lt for _, lt, _ in preds] == pred.t_ns.tolist()
    first, last = preds[0][2], preds[-1][2]
    assert first["data"] == "unknown" and first["confidence"] is None and first["valid"] is False
    assert last["data"] == "forward" and last["commanded"] == "forward"
    assert last["probabilities"]["forward"] == pytest.approx(0.9)
    (ch,) = [c for c in summary.channels.values() if c.topic == PREDICTED_TOPIC]
    assert ch.message_encoding == "json"
    schema = summary.schemas[ch.schema_id]
    assert schema.encoding == "jsonschema"
    assert "unknown" in json.loads(schema.data)["properties"]["data"]["enum"]
    # labelling the labelled copy again replaces the channel instead of stacking a second one
    again = copy_with_predictions(dst, tmp_path / "again.mcap", pred)
    with open(again, "rb") as f:
        topics = [c.topic for c in make_reader(f).get_summary().channels.values()]
    assert topics.count(PREDICTED_TOPIC) == 1


def test_mcap_copy_errors(tmp_path: Path, pred) -> None:
    src = _small_mcap(tmp_path / "rec.mcap")
    with pytest.raises(OutputError, match="is an input file"):
        copy_with_predictions(src, src, pred, force=True)
    bag = tmp_path / "rec.bag"
    bag.write_bytes(b"x")
    with pytest.raises(OutputError, match=r"not an \.mcap file; write \.parquet or \.csv instead"):
        copy_with_predictions(bag, tmp_path / "o.mcap", pred)
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap at all")
    with pytest.raises(RecordingError, match=r"Cannot copy .*junk.mcap as MCAP"):
        copy_with_predictions(junk, tmp_path / "o.mcap", pred)
    assert not (tmp_path / "o.mcap").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []
