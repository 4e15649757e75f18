"""`train`'s default for the classifiers: every recording trains, every epoch (issue 22).

Holding 15% of real terrain runs out to stop early stopped at epochs 1-2 of 30 (the held-out
runs differ from the training ones more than epochs do) and cost BorealTC's run-wise
cross-validation 12 points of accuracy and 18 of macro-F1 (tools/bench/real_data.py --cv).
"""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")

from typer.testing import CliRunner  # noqa: E402

from proprio_logs.cli import app  # noqa: E402
from proprio_logs.fusion import write_frame  # noqa: E402
from proprio_logs.learn.synthetic import synthetic_frame  # noqa: E402


@pytest.fixture
def recordings(tmp_path, pepper) -> list[str]:
    paths = []
    for s in (1, 2, 3, 4):
        p = tmp_path / f"r{s}.parquet"
        write_frame(synthetic_frame(pepper, seed=s, n_steps=300, source=f"r{s}.mcap"), p)
        paths.append(str(p))
    return paths


def _train(recordings: list[str], out, *extra: str) -> tuple[dict, str]:
    r = CliRunner().invoke(
        app,
        ["train", *recordings, "--profile", "pepper", "--kind", "lstm-ref", "--epochs", "3", "--patience", "1",
         "--json", "-o", str(out), "--force", *extra],
    )
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout), r.stderr


def test_default_trains_on_every_recording_every_epoch(tmp_path, recordings):
    doc, err = _train(recordings, tmp_path / "m.onnx")
    assert doc["val_recordings"] == [] and doc["recordings"] == 4
    assert len(doc["history"]) == 3 and doc["best_epoch"] == 3  # no early stop, the last epoch kept
    assert "held out" not in err


def test_holdout_still_validates_when_asked(tmp_path, recordings):
    doc, err = _train(recordings, tmp_path / "m.onnx", "--holdout", "0.15")
    assert len(doc["val_recordings"]) >= 1
    assert "held out for validation" in err and "(--holdout 0.15; --val to choose)" in err
