"""`proprio-logs label` and `proprio-logs diff-control` end to end (typer CliRunner, real files)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import polars as pl
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.cli._common import plural
from proprio_logs.export.activity_channels import DEVIATION_TOPIC, PREDICTED_TOPIC, PROBABILITIES_TOPIC
from proprio_logs.ingest import messages, read_labels

from .conftest import force_onset

pytestmark = pytest.mark.slow

runner = CliRunner()


def _run(*args: str):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture()
def rec(sims, tmp_path) -> Path:
    p = tmp_path / "grip.mcap"
    shutil.copy(sims["grip"], p)
    return p


def test_label_default_output_beside_input_and_summary(rec, shipped) -> None:
    before = rec.read_bytes()
    r = _run("label", rec)
    assert r.exit_code == 0, r.output
    out = rec.with_name("grip.labels.parquet")
    df = pl.read_parquet(out)
    assert df.columns[:4] == ["t_ns", "t_s", "predicted", "confidence"]
    assert [c for c in df.columns if c.startswith("p_")] == [f"p_{c}" for c in ("standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw")]
    assert set(df["predicted"]) <= {"standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw", "unknown"}
    assert set(df.filter(~pl.col("valid"))["predicted"]) <= {"unknown"}
    assert df["edge"].sum() == 30 and df.filter(pl.col("edge"))["valid"].all()  # the centred window's edges
    assert set(df["commanded"].drop_nulls()) == {"standing", "forward"}
    assert "pepper.onnx (shipped default for profile 'pepper')" in r.output
    assert "agreement with the commanded activity" in r.output and "predicted activity" in r.output
    assert rec.read_bytes() == before
    # never overwritten without --force
    r = _run("label", rec)
    assert r.exit_code == 2 and "exists; pass --force to replace it" in r.output
    assert _run("label", rec, "--force").exit_code == 0


def test_label_csv_and_mcap_copy_reads_back(rec, shipped, tmp_path) -> None:
    r = _run("label", rec, "-o", tmp_path / "l.csv")
    assert r.exit_code == 0, r.output
    csv = pl.read_csv(tmp_path / "l.csv")
    r = _run("label", rec, "-o", tmp_path / "l.mcap")
    assert r.exit_code == 0, r.output
    ann = read_labels(tmp_path / "l.mcap", PREDICTED_TOPIC)
    assert len(ann) == csv.height
    assert list(ann.labels) == csv["predicted"].to_list()
    assert ann.t_ns.tolist() == csv["t_ns"].to_list()
    topics_in = {m.topic for m in messages(rec)}
    copied = [m for m in messages(tmp_path / "l.mcap")]
    assert {m.topic for m in copied} == topics_in | {PREDICTED_TOPIC, PROBABILITIES_TOPIC, DEVIATION_TOPIC}
    assert len([m for m in copied if m.topic in topics_in]) == sum(1 for _ in messages(rec))
    assert {m.encoding for m in copied if m.topic == PREDICTED_TOPIC} == {"cdr"}  # the input's, not JSON


def test_label_online_equals_batch_and_reports_latency(rec, shipped, tmp_path) -> None:
    r = _run("label", rec, "--online", "-o", tmp_path / "online.parquet")
    assert r.exit_code == 0, r.output
    assert "per-step latency median" in r.output and "equal to the batch path" in r.output
    r = _run("label", rec, "--model", shipped / "pepper-causal.onnx", "-o", tmp_path / "batch.parquet")
    assert r.exit_code == 0, r.output
    a, b = pl.read_parquet(tmp_path / "online.parquet"), pl.read_parquet(tmp_path / "batch.parquet")
    assert a["predicted"].to_list() == b["predicted"].to_list()
    assert a["t_ns"].to_list() == b["t_ns"].to_list()
    assert (a["confidence"] - b["confidence"]).abs().max() < 1e-5


def test_label_many_files_one_bad_is_reported_and_skipped(rec, shipped, tmp_path) -> None:
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n garbage")
    other = tmp_path / "other.mcap"
    shutil.copy(rec, other)
    r = _run("label", rec, bad, other)
    assert r.exit_code == 2
    assert rec.with_name("grip.labels.parquet").exists() and other.with_name("other.labels.parquet").exists()
    assert not (tmp_path / "broken.labels.parquet").exists()
    lines = [ln for ln in r.output.splitlines() if "broken.mcap" in ln]
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert "1 of 3 recordings failed; the others were written." in r.output


def test_bad_inputs_give_one_line_and_exit_2(rec, shipped, tmp_path) -> None:
    r = _run("label", tmp_path / "missing.mcap")
    assert r.exit_code == 2
    assert r.output.strip().splitlines() == [f"error: Recording {tmp_path / 'missing.mcap'} does not exist; check the path."]  # named once
    r = _run("label", rec, "-o", tmp_path / "x.txt")
    assert r.exit_code == 2 and "has extension '.txt'; expected .parquet, .csv, .mcap, .bag or a rosbag2 folder" in r.output
    assert len(r.output.strip().splitlines()) == 1
    r = _run("label", rec, "-o", rec, "--force")
    assert r.exit_code == 2 and "is an input file; inputs are never overwritten" in r.output
    r = _run("diff-control", tmp_path / "missing.mcap")
    assert r.exit_code == 2 and f"Recording {tmp_path / 'missing.mcap'} does not exist; check the path." in r.output
    r = _run("label", rec, "--online", "--model", shipped / "pepper.onnx", "-o", tmp_path / "o.parquet")
    assert r.exit_code == 2 and "cannot run step by step" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("floor", ["grip", "slick"])
def test_diff_control_finds_the_interference(sims, shipped, tmp_path, floor) -> None:
    r = _run("diff-control", sims[floor], "--json-file", tmp_path / "d.json", "--csv", tmp_path / "d.csv")
    assert r.exit_code == 1, r.output
    devs = json.loads((tmp_path / "d.json").read_text())
    start = next(m.log_time_ns for m in messages(sims[floor]))
    onset = force_onset(floor, start)  # the pull's start: the wheels' load dates the deviation
    hits = [d for d in devs if d["kind"] == "interference" and d["commanded"] == "forward" and abs(d["start_s"] - onset) < 0.5]
    assert hits, (onset, devs)
    assert hits[0]["observed"] != "forward" and hits[0]["duration_s"] > 1.0
    csv = pl.read_csv(tmp_path / "d.csv")
    assert csv.height == len(devs) and set(csv["kind"]) <= {"interference", "ignored-command", "stalled"}
    assert csv.columns == list(devs[0])  # one serialiser: the CSV says what the JSON says
    assert csv["recording"].to_list() == [d["recording"] for d in devs]
    assert csv["start_s"].to_list() == pytest.approx([d["start_s"] for d in devs])
    assert csv["observed_sequence"].to_list() == [">".join(d["observed_sequence"]) for d in devs]
    assert f"{plural(len(devs), 'deviation')} (s from recording start)" in " ".join(r.output.split())


def test_diff_control_clean_drops_contradicted_steps(sims, shipped, tmp_path) -> None:
    from proprio_logs.fusion import read_frame

    r = _run("diff-control", sims["slick"], "--clean", tmp_path / "clean.parquet", "--json")
    assert r.exit_code == 1, r.output
    devs = json.loads(r.stdout)
    assert f"wrote {tmp_path / 'clean.parquet'}" in r.stderr
    frame = read_frame(tmp_path / "clean.parquet")
    t = frame.t_ns
    for d in devs:
        inside = (t >= d["start_ns"]) & (t < d["end_ns"])
        assert not frame.valid[inside].any()
        assert frame.df.filter(pl.Series(inside))["commanded"].null_count() == inside.sum()
