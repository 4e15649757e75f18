"""`evaluate` that compares fairly (issue 22, point 4): macro-F1 over the classes the test steps
have (the absent ones named), and models of different kinds scored on the same steps."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.metrics import f1_score
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.fusion import write_frame
from proprio_logs.learn.evaluate import common_steps, evaluate_predictions, score
from proprio_logs.types import Predictions

runner = CliRunner()


def test_macro_f1_leaves_out_classes_the_test_steps_lack():
    classes = ("a", "b", "c", "d")
    y_true = np.array([0, 0, 0, 1, 1, 2])
    y_pred = np.array([0, 0, 1, 1, 2, 3])  # d is predicted once but never true
    s = score(y_true, y_pred, classes)
    assert s.absent == ("d",)
    assert s.macro_f1 == pytest.approx(np.mean([0.8, 0.5, 0.0]))  # a, b, c; not d's 0
    assert s.macro_f1 > f1_score(y_true, y_pred, labels=[0, 1, 2, 3], average="macro", zero_division=0)
    assert s.per_class_f1 == {"a": pytest.approx(0.8), "b": 0.5, "c": 0.0, "d": None}
    assert s.per_class_precision["d"] == 0.0 and s.per_class_recall["d"] is None
    assert score(y_true[:3], y_true[:3], classes).absent == ("b", "c", "d")


def _pred(valid: np.ndarray, guess: np.ndarray, truth: list[str], classes=("a", "b")) -> Predictions:
    proba = np.full((len(valid), len(classes)), np.nan, np.float32)
    proba[valid] = np.eye(len(classes), dtype=np.float32)[guess[valid]]
    return Predictions(np.arange(len(valid), dtype=np.int64), classes, proba, valid, tuple(truth), "m")


def test_models_are_compared_on_the_steps_all_cover():
    truth = ["a"] * 5 + ["b"] * 5
    right = np.array([0] * 5 + [1] * 5)
    # a centred model: every step but the first two; a causal one: not its first four, wrong at 2 and 3 would be
    centred = _pred(np.array([False, False] + [True] * 8), right, truth)
    causal = _pred(np.array([False] * 4 + [True] * 6), right, truth)
    (among,) = common_steps([[centred], [causal]])
    assert among.tolist() == [False] * 4 + [True] * 6
    near = [np.zeros(10, bool)]
    own = evaluate_predictions([centred], near)
    fair = evaluate_predictions([centred], near, among=[among])
    assert own.all.n == 8 and own.common_steps is None
    assert fair.all.n == 6 and fair.common_steps == 6 and fair.coverage == own.coverage == 0.8


def test_evaluate_compare_cli(model_files, frames, tmp_path):
    rec = tmp_path / "test.parquet"
    write_frame(frames[2], rec)
    r = runner.invoke(app, ["evaluate", str(model_files["tcn"]), str(rec), "--compare", str(model_files["tcn-causal"]),
                            "--compare", str(model_files["lstm-ref"]), "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    cmp = doc["compare"]
    assert [c["path"] for c in cmp] == [str(model_files[k]) for k in ("tcn", "tcn-causal", "lstm-ref")]
    n = {c["all"]["n"] for c in cmp}
    assert len(n) == 1 and n == {cmp[0]["common_steps"]}
    assert doc["evaluation"]["all"]["n"] > cmp[0]["common_steps"]  # on its own it covers more
    r = runner.invoke(app, ["evaluate", str(model_files["tcn"]), str(rec), "--compare", str(model_files["tcn-causal"])])
    assert r.exit_code == 0, r.output
    assert "Compared on the" in r.stdout and "labelled steps every model covers" in r.stdout
    r = runner.invoke(app, ["evaluate", str(model_files["tcn"]), str(rec), "--compare", str(model_files["lstm-ref"]),
                            "-o", str(tmp_path / "out/")])
    assert r.exit_code == 2 and "--compare, --ablation and --truth run in this process" in r.stderr
