"""diff-control and label on the shipped sample_logs/ with the shipped models (skipped until both exist)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.ingest import read_labels

ROOT = Path(__file__).resolve().parents[2]
SAMPLE_LOGS = ROOT / "sample_logs"
MODELS = ROOT / "models"

pytestmark = pytest.mark.slow

runner = CliRunner()


def _sample(name: str) -> Path:
    p = SAMPLE_LOGS / name
    if not p.exists() or not (MODELS / "pepper.onnx").exists():
        pytest.skip(f"{p} or models/pepper.onnx not there yet")
    return p


def _truth_onsets(path: Path, start_s: float) -> list[tuple[float, str, str]]:
    """(onset s, commanded, actual) of ground-truth runs >= 1 s that differ from the command."""
    import sys

    sys.path.insert(0, str(ROOT / "tools"))
    from score_diff_control import truth_events

    return [((s / 1e9) - start_s, c, a) for s, _, c, a in truth_events(path)]


@pytest.mark.parametrize("name", ["pepper_interference.mcap", "pepper_skipped_command.mcap"])
def test_sample_events_show_in_diff_control(name, tmp_path) -> None:
    path = _sample(name)
    r = runner.invoke(app, ["diff-control", str(path), "--json-file", str(tmp_path / "d.json")])
    assert r.exit_code == 1, r.output
    devs = json.loads((tmp_path / "d.json").read_text())
    start = (int(devs[0]["start_ns"]) - devs[0]["start_s"] * 1e9) / 1e9
    truth = _truth_onsets(path, start)
    assert truth
    for onset, commanded, _ in truth:
        assert any(abs(d["start_s"] - onset) <= 0.5 and d["commanded"] == commanded for d in devs), (onset, devs)


def test_sample_script_has_no_deviation() -> None:
    path = _sample("pepper_script.mcap")
    r = runner.invoke(app, ["diff-control", str(path)])
    assert r.exit_code == 0, r.output
    assert "no deviation between control and body" in r.output


def test_sample_label_mcap_copy_reads_back(tmp_path) -> None:
    path = _sample("pepper_interference.mcap")
    out = tmp_path / "labelled.mcap"
    r = runner.invoke(app, ["label", str(path), "-o", str(out)])
    assert r.exit_code == 0, r.output
    ann = read_labels(out, "/activity/predicted")
    assert len(ann) > 100 and set(ann.labels) <= {"standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw", "unknown"}


def test_wheels_come_from_the_labelling_pass(monkeypatch):
    """diff_control decodes the wheel streams with the labelled ones: no second read of the file."""
    import proprio_logs.analyze.physical as physical
    import proprio_logs.ingest.recording as reading
    from proprio_logs.api import diff_control_file

    path = _sample("pepper_interference.mcap")
    reads = []
    read = reading.read_source

    def counted(*a, **k):
        reads.append(k["path"])
        return read(*a, **k)

    monkeypatch.setattr(reading, "read_source", counted)
    res = diff_control_file(path)
    assert reads == [path]
    assert set(res.label.recording.extras) == set(physical.WHEEL_STREAMS)
    assert set(res.label.recording.streams) == {"joint", "imu", "current"}
    assert res.physical and res.deviations[0].kind == "interference"


def test_extra_sensors_the_file_lacks_do_not_stop_labelling():
    from proprio_logs import api
    from proprio_logs.ingest import open_recording
    from proprio_logs.profiles import JointStateSensor, load_profile

    path = _sample("pepper_interference.mcap")
    missing = JointStateSensor("ghost", "/no_such_topic", "position", ("A",), "g_", (0.0,), (1.0,))
    rec = open_recording(path, load_profile("pepper"), extra_sensors=(missing,))
    plain = api.open_recording(path, extras=False)
    assert rec.extras == {} and rec.streams.keys() == plain.streams.keys()
    assert (api.label(rec).predictions.predicted == api.label(plain).predictions.predicted).all()


def test_label_reports_the_body_check_where_the_body_was_dragged(tmp_path) -> None:
    """`label` alone would say "forward" through the drag (its classifier learnt commanded
    motion); the physical cross-check's finding is printed under its summary, at the drag."""
    path = _sample("pepper_interference.mcap")
    r = runner.invoke(app, ["label", str(path), "-o", str(tmp_path / "l.parquet")])
    assert r.exit_code == 0, r.output
    line = next(ln for ln in r.output.splitlines() if ln.startswith("body check:"))
    assert "body backward, commanded forward (interference" in line
    start_s = float(line.split()[2].split("-")[0])
    from proprio_logs.ingest import inspect

    onset, commanded, _ = _truth_onsets(path, inspect(path).start_ns / 1e9)[0]
    assert commanded == "forward" and abs(start_s - onset) <= 0.5
    quiet = runner.invoke(app, ["label", str(path), "-o", str(tmp_path / "q.parquet"), "--no-physical"])
    assert quiet.exit_code == 0 and "body check" not in quiet.output
    clean = runner.invoke(app, ["label", str(_sample("pepper_script.mcap")), "-o", str(tmp_path / "c.parquet")])
    assert clean.exit_code == 0 and "body check" not in clean.output


def test_a_failing_body_check_leaves_the_labels_and_warns(tmp_path, monkeypatch) -> None:
    import proprio_logs.analyze.control as control
    from proprio_logs.errors import ProprioLogsError

    def broken(*a, **k):
        raise ProprioLogsError("IMU orientation is all NaN")

    monkeypatch.setattr(control, "body_check", broken)
    out = tmp_path / "l.parquet"
    r = runner.invoke(app, ["label", str(_sample("pepper_interference.mcap")), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert out.is_file() and "physical cross-check skipped: IMU orientation is all NaN" in r.output


def test_label_says_why_steps_are_unknown(tmp_path) -> None:
    """The centred default labels the (window - 1) steps at the recording's edges from a padded
    window, flagged ``edge`` (issue 22): nothing is unknown, so the summary names no cause."""
    import polars as pl

    from proprio_logs.learn import default_model_path, load_model

    path = _sample("pepper_interference.mcap")
    md = load_model(default_model_path("pepper")).metadata
    r = runner.invoke(app, ["label", str(path), "-o", str(tmp_path / "l.parquet")])
    assert r.exit_code == 0, r.output
    assert "without a full model window" not in r.output and "sensor value missing" not in r.output
    df = pl.read_parquet(tmp_path / "l.parquet")
    assert df["edge"].sum() == md.window - 1 and df["valid"].all()
