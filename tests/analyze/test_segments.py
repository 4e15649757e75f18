"""``label --segments`` end to end: a simulated arm-motions MCAP, an lda-prefix model trained on it
with ``train``, each segment labelled; the decision's stable point checked against the model itself."""

from __future__ import annotations

import json

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.learn.segment_label import stable_from

pytest.importorskip("mujoco")
pytest.importorskip("torch")
runner = CliRunner()


def test_stable_from_is_where_the_last_change_ends() -> None:
    assert stable_from(np.array([3, 3, 3])) == 1
    assert stable_from(np.array([1, 2, 2, 1, 1])) == 4
    assert stable_from(np.array([0, 0, 1])) == 3


@pytest.fixture(scope="module")
def arm_run(tmp_path_factory):
    from proprio_logs.sim import simulate

    d = tmp_path_factory.mktemp("segments")
    rec = d / "arm.mcap"
    simulate("pepper", "arm-motions", 11, rec, duration_s=120)
    model = d / "lda.onnx"
    r = runner.invoke(app, ["train", str(rec), "--profile", "pepper", "--kind", "lda-prefix", "-o", str(model)])
    assert r.exit_code == 0, r.output
    return rec, model


def test_label_segments_table_json_and_console(arm_run, tmp_path) -> None:
    from proprio_logs.api import load_frames
    from proprio_logs.learn.segments import open_segment_model, segment_sequences

    rec, model = arm_run
    out = tmp_path / "arm.segments.csv"
    r = runner.invoke(app, ["label", str(rec), "--segments", "-m", str(model), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    segs = doc["segments"]
    table = pl.read_csv(out)
    assert table.columns[:3] == ["segment", "start_s", "end_s"] and table.height == len(segs) == doc["n_segments"] >= 10
    assert table["predicted"].to_list() == [s["predicted"] for s in segs]
    assert table["stable_from"].to_list() == [s["stable_from"] for s in segs]
    # the recording the model was trained on: every full segment is recognised
    full = [s for s in segs if s["readings"] == 70]
    assert full and all(s["correct"] for s in full) and doc["accuracy"] >= 0.9
    assert all(1 <= s["stable_from"] <= s["readings"] for s in segs)
    assert all(s["end_s"] - s["start_s"] == pytest.approx(7.0, abs=0.15) for s in full)
    # stable_from is the model's own: the class changes at reading stable_from - 1 and never after
    sm = open_segment_model(model)
    seqs, labs = segment_sequences(load_frames([rec], sm.profile), sm.metadata.attributes, max_len=70)
    assert labs == [s["annotated"] for s in segs]
    for seq, s in zip(seqs, segs):
        cls = [sm.metadata.classes[int(sm.predict_prefix([seq], n).argmax())] for n in range(1, len(seq) + 1)]
        assert set(cls[s["stable_from"] - 1 :]) == {s["predicted"]}
        assert s["stable_from"] == 1 or cls[s["stable_from"] - 2] != s["predicted"]
    r = runner.invoke(app, ["label", str(rec), "--segments", "-m", str(model), "-o", str(tmp_path / "t.parquet")],
                      env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    assert "segments by lda.onnx" in r.stdout and "stable from" in r.stdout and "segments right:" in r.stdout
    assert pl.read_parquet(tmp_path / "t.parquet").equals(table.cast(pl.read_parquet(tmp_path / "t.parquet").schema))


def test_label_segments_errors_name_the_fix(arm_run, tmp_path) -> None:
    from proprio_logs.learn.defaults import default_model_path

    rec, model = arm_run
    r = runner.invoke(app, ["label", str(rec), "--segments", "-o", str(tmp_path / "x.parquet")])
    assert r.exit_code == 2 and "--segments needs -m, a segment model" in r.output
    step_model = default_model_path("pepper")
    if step_model is not None:
        r = runner.invoke(app, ["label", str(rec), "--segments", "-m", str(step_model), "-o", str(tmp_path / "y.parquet")])
        assert r.exit_code == 2 and "label --segments needs a segment model" in r.output
    r = runner.invoke(app, ["label", str(rec), "--segments", "-m", str(model), "-o", str(tmp_path / "z.mcap")])
    assert r.exit_code == 2 and "has extension '.mcap'; expected .parquet, .csv or a folder" in r.output
    r = runner.invoke(app, ["label", str(rec), "--segments", "-m", str(model), "--online"])
    assert r.exit_code == 2 and "drop --online/--follow" in r.output
    assert not list(tmp_path.iterdir())  # no error left an output behind


def test_label_segments_of_several_carries_on_past_a_bad_one_and_counts(arm_run, tmp_path) -> None:
    rec, model = arm_run
    good = tmp_path / "good.mcap"
    good.write_bytes(rec.read_bytes())
    r = runner.invoke(app, ["label", str(good), str(tmp_path / "nope.mcap"), "--segments", "-m", str(model)])
    assert r.exit_code == 2, r.output
    assert (tmp_path / "good.segments.parquet").is_file()
    assert "1 of 2 recordings failed; the others were labelled." in " ".join(r.stderr.split())
