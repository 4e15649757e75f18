"""Training time (issue 13, point 12): numpy-drawn dropout masks, early stop on a validation
plateau, a held-out split by recording, parallel reading, and the report of where time went."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from proprio_logs.learn.models import Dropout, Tcn, seed_dropout  # noqa: E402
from proprio_logs.learn.train import EpochLog, plateau, train  # noqa: E402


def _log(epoch: int, acc: float, loss: float = 1.0) -> EpochLog:
    return EpochLog(epoch, 0.0, 0.0, acc, loss, 0.0)


def test_dropout_masks_from_numpy_are_seeded_and_vanish_in_eval():
    x = torch.ones(64, 32, 29)
    a, b = Dropout(0.1), Dropout(0.1)
    a.rng, b.rng = np.random.default_rng(5), np.random.default_rng(5)
    ya, yb = a(x), b(x)
    assert torch.equal(ya, yb)
    dropped = float((ya == 0).float().mean())
    assert 0.09 < dropped < 0.11
    assert torch.allclose(ya[ya != 0], torch.tensor(1 / 0.9))
    a.eval()
    assert a(x) is x
    net1, net2 = Tcn(4, 3), Tcn(4, 3)
    seed_dropout(net1, 1)
    seed_dropout(net2, 1)
    masks = [m.rng.integers(0, 9, 4).tolist() for m in net1.modules() if isinstance(m, Dropout)]
    assert masks == [m.rng.integers(0, 9, 4).tolist() for m in net2.modules() if isinstance(m, Dropout)]
    assert len({tuple(m) for m in masks}) == len(masks)  # each layer its own stream


def test_plateau_is_patience_epochs_without_a_new_best():
    h = [_log(1, 0.5), _log(2, 0.7), _log(3, 0.7, 0.9), _log(4, 0.6), _log(5, 0.69)]
    assert not plateau(h[:3], 2)  # epoch 3: same accuracy, lower loss is a gain
    assert not plateau(h[:4], 2)
    assert plateau(h, 2)
    assert not plateau(h, 3) and not plateau(h, 0)
    assert not plateau([EpochLog(i, 0.0, 0.0, None, None, 0.0) for i in range(9)], 2)


def test_tcn_training_is_reproducible_with_dropout(frames, pepper):
    a = train(frames[:1], pepper, kind="tcn", epochs=2, seed=3)
    b = train(frames[:1], pepper, kind="tcn", epochs=2, seed=3)
    c = train(frames[:1], pepper, kind="tcn", epochs=2, seed=4)
    assert [h.loss for h in a.history] == [h.loss for h in b.history]
    assert [h.loss for h in a.history] != [h.loss for h in c.history]


def test_holdout_early_stop_and_report(frames, pepper):
    res = train(frames, pepper, kind="lstm-ref", epochs=40, holdout=0.3, patience=2, seed=0, lr=3e-3)
    tr = res.metadata.training
    assert len(tr["val_recordings"]) == 1 and set(tr["recordings"]) | set(tr["val_recordings"]) == {"syn1.mcap", "syn2.mcap", "syn3.mcap"}
    assert res.stopped_early and tr["stopped_early"] is True  # 40 epochs on 4 minutes of data: a plateau
    assert len(res.history) == res.best_epoch + 2 == tr["epochs"] and tr["best_epoch"] == res.best_epoch
    best = res.history[res.best_epoch - 1].val_accuracy
    assert res.metadata.metrics["val_accuracy"] == best == max(h.val_accuracy for h in res.history)
    assert set(res.timings) == {"windows", "epochs", "validation", "stats"}
    line = res.report(40)
    assert line.startswith(f"{len(res.history)} of 40 epochs, stopped early: no validation gain, best epoch {res.best_epoch}, ")
    assert " s per epoch (" in line and "windows/s); windows " in line
    assert train(frames[:2], pepper, kind="lstm-ref", epochs=1, holdout=0.3).metadata.training["val_recordings"] == []  # < 3 recordings


def test_bad_holdout_and_batch(frames, pepper):
    from proprio_logs.errors import ModelError

    with pytest.raises(ModelError, match=r"holdout must be a share of the recordings in \[0, 1\), got 1.0"):
        train(frames, pepper, kind="lstm-ref", epochs=1, holdout=1.0)
    with pytest.raises(ModelError, match="batch size must be at least 2 windows"):
        train(frames, pepper, kind="lstm-ref", epochs=1, batch_size=1)


def test_frames_read_by_two_processes_equal_the_serial_ones(tmp_path, pepper):
    from proprio_logs.api import load_frames
    from proprio_logs.fusion import write_frame
    from proprio_logs.learn.synthetic import synthetic_frame

    paths = []
    for s in (1, 2, 3):
        p = tmp_path / f"f{s}.parquet"
        write_frame(synthetic_frame(pepper, seed=s, n_steps=300, source=f"f{s}.mcap"), p)
        paths.append(p)
    done: list = []
    two = load_frames(paths, pepper, workers=2, on_frame=done.append)
    one = load_frames(paths, pepper)
    assert done == paths
    assert [f.df.equals(g.df) for f, g in zip(one, two)] == [True] * 3


def test_cli_holds_out_stops_early_and_reports(tmp_path, pepper):
    import json

    from typer.testing import CliRunner

    from proprio_logs.cli import app
    from proprio_logs.fusion import write_frame
    from proprio_logs.learn.synthetic import synthetic_frame

    paths = []
    for s in (1, 2, 3, 4):
        p = tmp_path / f"r{s}.parquet"
        write_frame(synthetic_frame(pepper, seed=s, n_steps=400, source=f"r{s}.mcap"), p)
        paths.append(str(p))
    out = tmp_path / "m.onnx"
    r = CliRunner().invoke(app, ["train", *paths, "--profile", "pepper", "--kind", "lstm-ref", "--epochs", "3",
                                 "--patience", "1", "--holdout", "0.15", "--json", "-o", str(out)])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    # round(0.15 * 4) is 1, but stratification holds out one more: a class two recordings have needs one of them
    val = doc["val_recordings"]
    assert len(val) == 2 and doc["recordings"] == 4
    assert all(b["recording"] not in val for b in doc["val_blocks"])  # a class only one recording has
    assert len(doc["history"]) <= 3 and 1 <= doc["best_epoch"] <= len(doc["history"])
    assert set(doc["timings"]) == {"windows", "epochs", "validation", "stats"}
    assert f"held out for validation: 2 recordings ({', '.join(val)})" in r.stderr
    assert "(--holdout 0.15; --val to choose)" in r.stderr
    assert f"trained: {len(doc['history'])}" in r.stderr and f"best epoch {doc['best_epoch']}, " in r.stderr
    r = CliRunner().invoke(app, ["train", *paths, "--profile", "pepper", "--kind", "lstm-ref", "--epochs", "2",
                                 "--holdout", "0", "--json", "-o", str(out), "--force"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["val_recordings"] == [] and len(doc["history"]) == 2 and "held out" not in r.stderr
