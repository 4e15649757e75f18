"""`info` measures rates and gaps on the clock fusion uses (issue 13, point 6)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.ingest import inspect
from proprio_logs.ingest.recording import inspect_clocks
from proprio_logs.ingest.streams import StampCollector
from proprio_logs.ingest.summary import summarize
from proprio_logs.writers import RecordingWriter

from ._gen import T0

runner = CliRunner()
JS = "sensor_msgs/msg/JointState"
BURST = 34  # messages logged together: the recorder wrote them 0.68 s apart, as on the real bag


def _bursty(path: Path, fmt: str) -> Path:
    """50 Hz header stamps, logged in bursts: log time's largest gap 0.68 s, the stamps' 0.02 s."""
    with RecordingWriter(path, format=fmt) as w:  # type: ignore[arg-type]
        for i in range(340):
            t = T0 + i * 20_000_000
            log = T0 + (i // BURST + 1) * BURST * 20_000_000 + i
            w.write("/joint_states", JS, t, {"name": ["a", "b"], "position": [0.1 * i, -0.1 * i]}, log_time_ns=log)
            if i % 100 == 0:
                w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": "standing"}, log_time_ns=log)
    return path


@pytest.mark.parametrize("fmt", ["mcap-ros2", "bag"])
def test_info_gaps_on_header_stamps_by_default(tmp_path: Path, fmt: str) -> None:
    path = _bursty(tmp_path / ("r.bag" if fmt == "bag" else "r.mcap"), fmt)
    s = summarize(path)
    assert s["time_source"] == "header"
    js = next(t for t in s["topics"] if t["topic"] == "/joint_states")
    assert js["clock"] == "header" and js["max_gap_s"] == pytest.approx(0.02) and js["rate_hz"] == pytest.approx(50.0)
    ann = next(t for t in s["topics"] if t["topic"] == "/activity/commanded")
    assert ann["clock"] == "log"  # a String has no header: log time, as fusion reads it
    log = summarize(path, time_source="log")
    js = next(t for t in log["topics"] if t["topic"] == "/joint_states")
    assert log["time_source"] == "log" and js["clock"] == "log" and js["max_gap_s"] == pytest.approx(0.68, abs=1e-6)
    assert inspect(path).topics["/joint_states"].max_gap_ns == pytest.approx(680_000_000, abs=1_000)  # library default


def test_info_cli_says_which_clock(tmp_path: Path) -> None:
    path = _bursty(tmp_path / "r.mcap", "mcap-ros2")
    r = runner.invoke(app, ["info", str(path)], env={"COLUMNS": "120"})
    assert r.exit_code == 0, r.output
    assert "times: header" in r.stdout and "clock" in r.stdout and "0.020" in r.stdout and "0.680" not in r.stdout
    r = runner.invoke(app, ["info", str(path), "--time-source", "log", "--json"])
    s = json.loads(r.stdout)
    assert s["time_source"] == "log" and {t["clock"] for t in s["topics"]} == {"log"}
    assert max(t["max_gap_s"] for t in s["topics"] if t["topic"] == "/joint_states") == pytest.approx(0.68, abs=1e-6)
    r = runner.invoke(app, ["info", str(path), "--time-source", "publish", "--json"])
    s = json.loads(r.stdout)  # the writer publishes at the header stamp
    assert s["time_source"] == "publish" and next(t for t in s["topics"] if t["topic"] == "/joint_states")["max_gap_s"] == pytest.approx(0.02)
    r = runner.invoke(app, ["info", str(path), "--time-source", "wall"])
    assert r.exit_code == 2


def test_header_stamps_are_copied_not_decoded_one_by_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = _bursty(tmp_path / "r.mcap", "mcap-ros2")
    calls = []
    original = StampCollector.row
    monkeypatch.setattr(StampCollector, "row", lambda self, msg: calls.append(1) or original(self, msg))
    meta, clocks = inspect_clocks(path, time_source="header")
    assert clocks["/joint_states"] == "header" and meta.topics["/joint_states"].count == 340
    assert len(calls) < 20  # only messages no layout covers (the few Strings)


def test_header_info_holds_no_images(tmp_path: Path) -> None:
    """A camera beside the joints: header stamps of both are read a chunk at a time."""
    import tracemalloc

    path = tmp_path / "cam.mcap"
    image = np.random.default_rng(0).integers(0, 255, 300_000, dtype=np.uint8)
    with RecordingWriter(path, compression="none") as w:  # type: ignore[arg-type]
        for i in range(2000):
            t = T0 + i * 20_000_000
            w.write("/j", JS, t, {"name": ["a", "b"], "position": [float(i), -float(i)]})
            if i % 50 == 0:
                w.write("/camera", "sensor_msgs/msg/Image", t, {
                    "height": 300, "width": 1000, "encoding": "mono8", "step": 1000, "data": np.roll(image, i)})
    tracemalloc.start()
    meta, clocks = inspect_clocks(path, time_source="header")
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert clocks == {"/j": "header", "/camera": "header"} and meta.topics["/camera"].count == 40
    assert meta.topics["/camera"].max_gap_ns == 1_000_000_000
    assert peak < 6 * 1_500_000  # 12 MB of images, a few chunks at most
