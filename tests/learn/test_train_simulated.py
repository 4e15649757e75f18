"""End to end on the simulator's recordings: a tiny model generalises to another recording."""

from __future__ import annotations

import pytest

pytest.importorskip("mujoco")


@pytest.mark.slow
def test_tiny_model_on_short_simulated_recordings(tmp_path, pepper):
    from proprio_logs.api import load_frames
    from proprio_logs.learn.artifact import save_model
    from proprio_logs.learn.evaluate import evaluate
    from proprio_logs.learn.inference import load_model
    from proprio_logs.learn.train import train
    from proprio_logs.sim import simulate

    paths = []
    for seed in (7, 8):
        p = tmp_path / f"pepper-{seed}.mcap"
        simulate("pepper", "script", seed, p, duration_s=75)
        paths.append(p)
    tr, te = load_frames(paths, pepper)
    # from one 75 s recording only per-recording-invariant inputs generalise (gyro + motor currents);
    # all 50 attributes need several recordings (absolute heading, joint offsets differ per run)
    g = pepper.attribute_groups()
    res = train([tr], pepper, kind="tcn-causal", attributes=g["angular_velocity"] + g["current"], epochs=8, seed=0)
    out = save_model(res.model, res.metadata, tmp_path / "tiny.onnx")
    ev, preds = evaluate(load_model(out, pepper), [te])
    assert len(set(te.df["commanded"].drop_nulls())) >= 4
    assert ev.all.n > 500
    assert ev.all.accuracy > 0.5, ev.all.per_class_accuracy  # chance: 1/7
