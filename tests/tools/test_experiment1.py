"""tools/experiment1.py end to end on a small grid: two short recordings, every kind (the method's three
and ours, lda-prefix and gru-prefix), curves and margins out."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("torch")

TOOL = Path(__file__).resolve().parents[2] / "tools" / "experiment1.py"


@pytest.mark.slow
def test_tool_runs_end_to_end_on_a_small_grid(tmp_path) -> None:
    out = tmp_path / "exp1.json"
    png = tmp_path / "exp1.png"
    proc = subprocess.run(
        [sys.executable, str(TOOL), "--data", str(tmp_path / "data"), "--train-seeds", "5", "--test-seeds", "6",
         "--duration", "80", "--max-len", "20", "--epochs", "2", "--readings", "1,10,20", "--json", str(out), "--plot", str(png)],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "| model | n=1 | n=10 | n=20 | 100% from n |" in proc.stdout
    res = json.loads(out.read_text())
    assert set(res["models"]) == {"hausdorff-nn", "lstm-per-n", "lstm-mixed", "gru-prefix", "lda-prefix"}
    # ours against the best of the method's three at every n, as models/README.md quotes it
    assert "lda-prefix less the method's best: worst " in proc.stdout and "gru-prefix less the method's best" in proc.stdout
    assert res["models"]["lda-prefix"]["n_train"] == res["models"]["hausdorff-nn"]["n_train"] > 0
    for d in res["models"].values():
        assert d["readings"] == list(range(1, 21)) and len(d["accuracy"]) == 20
        assert all(0.0 <= a <= 1.0 for a in d["accuracy"])
    assert png.read_bytes()[:4] == b"\x89PNG"
    # noise: each model against chance with intervals, lda-prefix's shrinkage per n, each segment's hits
    assert "Against chance (one-sided exact binomial test" in proc.stdout and "lda-prefix: not above chance at n=" in proc.stdout
    assert "lda-prefix shrinkage by n (7 folds by segment of the training set" in proc.stdout
    lda = res["models"]["lda-prefix"]
    assert len(lda["lda"]["shrinkage"]) == 20 and [len(h) for h in lda["hits"]] == lda["count"]
    assert abs(lda["hits"][9].count("1") / lda["count"][9] - lda["accuracy"][9]) < 1e-9
    again = subprocess.run(
        [sys.executable, str(TOOL), "--data", str(tmp_path / "data"), "--train-seeds", "5", "--test-seeds", "6",
         "--duration", "80", "--max-len", "20", "--kinds", "lda-prefix,hausdorff-nn", "--reuse", "lda-prefix"],
        capture_output=True, text=True, timeout=600,
    )
    assert again.returncode == 0, again.stderr[-2000:]
    assert "lda-prefix: " in again.stdout and "reused experiment1-lda-prefix.onnx" in again.stdout
    assert "hausdorff-nn: " in again.stdout and "reused experiment1-hausdorff-nn.onnx" not in again.stdout
