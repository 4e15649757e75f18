"""Segment classifiers (the method's experiment 1) and early recognition, on synthetic segments.

Three motions of 20 readings on the joints: ``up`` and ``up_then_down`` share their first 10
readings, ``down`` differs from the first. Every kind is trained in about a second, written as
ONNX, and must match its torch module; the curves must show the shared prefix.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.learn.early import early_segments, early_steps, plot_early
from proprio_logs.learn.segments import (
    SEGMENT_KINDS,
    open_segment_model,
    save_segment_model,
    segment_sequences,
    steps_since_change,
    train_segments,
)
from proprio_logs.learn.synthetic import synthetic_frame

L = 20
ARM = ("j_LShoulderPitch", "j_LElbowRoll", "j_LShoulderRoll")
SHAPES = {
    "up": lambda u: np.minimum(u, 0.5) * 2,
    "up_then_down": lambda u: np.where(u <= 0.5, np.minimum(u, 0.5) * 2, 2 - 2 * u),
    "down": lambda u: -np.minimum(u, 0.5) * 2,
}


def motion_frame(pepper, seed: int, reps: int = 8):
    """A synthetic Pepper frame whose commanded runs are 5 standing steps then one motion of ``L``
    readings, ``reps`` rounds of all three, drawn on the left arm's joints with noise."""
    import polars as pl

    rng = np.random.default_rng(seed)
    labels, arm = [], []
    for _ in range(reps):
        for name in rng.permutation(list(SHAPES)):
            labels += ["standing"] * 5 + [str(name)] * L
            arm += [0.0] * 5 + list(0.4 * SHAPES[str(name)](np.arange(1, L + 1) / L))
    n = len(labels)
    f = synthetic_frame(pepper, seed=seed, n_steps=n, source=f"motions{seed}.mcap")
    arm = np.asarray(arm)
    cols = {a: arm * k + rng.normal(0, 0.02, n) for k, a in enumerate(ARM, 1)}
    df = f.df.with_columns([pl.Series(a, v) for a, v in cols.items()] + [pl.Series("commanded", labels), pl.Series("valid", [True] * n)])
    return dataclasses.replace(f, df=df)


@pytest.fixture(scope="module")
def motion_frames(pepper):
    return [motion_frame(pepper, s) for s in (1, 2, 3)]


@pytest.fixture(scope="module")
def segment_files(motion_frames, pepper, tmp_path_factory):
    d = tmp_path_factory.mktemp("segment_models")
    out = {}
    for kind, ep in (("hausdorff-nn", None), ("lstm-mixed", 25), ("lstm-per-n", 80), ("gru-prefix", 25), ("lda-prefix", None)):
        res = train_segments(motion_frames[:2], pepper, kind=kind, attributes=ARM, max_len=L, epochs=ep, lengths=(1, 5, 10, 15), batch_size=8)
        out[kind] = (res, save_segment_model(res, d / f"{kind}.onnx"))
    return out


def test_segments_are_runs_from_their_start(motion_frames) -> None:
    seqs, labs = segment_sequences(motion_frames[:1], ("j_LShoulderPitch",), max_len=L)
    assert len(seqs) == 3 * 8 and set(labs) == set(SHAPES)
    assert all(s.shape == (L, 1) for s in seqs)
    k = steps_since_change(motion_frames[0])
    assert list(k[:7]) == [1, 2, 3, 4, 5, 1, 2]


@pytest.mark.parametrize("kind", list(SEGMENT_KINDS))
def test_segment_model_onnx_matches_torch_at_every_length(segment_files, motion_frames, kind) -> None:
    import torch

    res, path = segment_files[kind]
    m = open_segment_model(path)
    assert m.metadata.kind == kind and m.metadata.classes == tuple(sorted(SHAPES)) and m.metadata.window == L
    assert m.metadata.training["segment"] is True
    seqs, _ = segment_sequences(motion_frames[2:], m.metadata.attributes, max_len=L)
    for n in (1, 4, 10, 20):
        onnx_p = m.predict_prefix(seqs[:5], n)
        with torch.no_grad():
            torch_p = res.model(torch.from_numpy(np.stack([s[:n] for s in seqs[:5]]))).numpy()
        assert np.abs(onnx_p - torch_p).max() < 1e-4
    with pytest.raises(ModelError, match="classifies 1 to 20 readings"):
        m.predict_prefix(seqs[:1], L + 1)


@pytest.mark.parametrize("kind", list(SEGMENT_KINDS))
def test_curve_rises_after_the_shared_prefix(segment_files, motion_frames, kind, tmp_path) -> None:
    curve = early_segments(open_segment_model(segment_files[kind][1]), motion_frames[2:])
    assert curve.readings == list(range(1, L + 1)) and curve.count == [24] * L
    # up and up_then_down are one motion for 10 readings: at most 2 of 3 classes are certain
    assert curve.at(5) < 0.9
    assert curve.at(L) >= 0.9, curve.accuracy
    json.dumps(curve.to_dict())


def test_hausdorff_nn_is_nearest_centroid(segment_files, motion_frames) -> None:
    from proprio_logs.learn.hausdorff import hausdorff

    res, path = segment_files["hausdorff-nn"]
    m = open_segment_model(path)
    seqs, _ = segment_sequences(motion_frames[2:], m.metadata.attributes, max_len=L)
    cents = res.model.centroids.numpy()
    for n in (3, 20):
        want = [int(np.argmin([hausdorff(s[:n], c[:n]) for c in cents])) for s in seqs[:6]]
        assert list(m.predict_prefix(seqs[:6], n).argmax(1)) == want


def test_per_step_model_latency_curve_and_plot(model_files, frames, segment_files, motion_frames, tmp_path) -> None:
    from proprio_logs.learn.inference import load_model

    steps = early_steps(load_model(model_files["tcn-causal"]), frames[2:], max_n=30)
    assert len(steps.accuracy) == 30 and sum(steps.count) > 0 and not steps.segment_model
    seg = early_segments(open_segment_model(segment_files["gru-prefix"][1]), motion_frames[2:])
    png = plot_early([seg, steps], tmp_path / "early.png", title="test")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_errors_name_the_fix(pepper, motion_frames, frames, segment_files) -> None:
    with pytest.raises(ModelError, match="no segment model kind"):
        train_segments(motion_frames[:1], pepper, kind="tcn")
    with pytest.raises(ModelError, match="No training segments of 70 valid readings"):
        train_segments(motion_frames[:1], pepper, kind="hausdorff-nn", max_len=70)
    with pytest.raises(ModelError, match="annotated with a class of model"):
        early_segments(open_segment_model(segment_files["hausdorff-nn"][1]), frames[:1])


def test_cli_train_kind_and_evaluate_early(motion_frames, tmp_path) -> None:
    from typer.testing import CliRunner

    from proprio_logs.cli import app
    from proprio_logs.fusion.frame_io import write_frame

    paths = []
    for i, f in enumerate(motion_frames):
        write_frame(f, tmp_path / f"m{i}.parquet")
        paths.append(str(tmp_path / f"m{i}.parquet"))
    runner = CliRunner()
    model = tmp_path / "hnn.onnx"
    r = runner.invoke(app, ["train", *paths[:2], "--profile", "pepper", "--kind", "hausdorff-nn", "-o", str(model)])
    # the default prefix is the method's 70 readings; these segments have 20
    assert r.exit_code == 2 and "No training segments of 70 valid readings" in r.output and not model.exists()


def test_cli_evaluate_early_json_and_plot(segment_files, motion_frames, tmp_path) -> None:
    from typer.testing import CliRunner

    from proprio_logs.cli import app
    from proprio_logs.fusion.frame_io import write_frame

    write_frame(motion_frames[2], tmp_path / "test.parquet")
    runner = CliRunner()
    path = segment_files["gru-prefix"][1]
    r = runner.invoke(app, ["evaluate", str(path), str(tmp_path / "test.parquet"), "--early", "--json", "--plots", str(tmp_path / "p")])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["early"]["readings"] == list(range(1, L + 1)) and len(doc["early"]["accuracy"]) == L
    assert (tmp_path / "p" / "gru-prefix-early.png").read_bytes()[:4] == b"\x89PNG"
    r = runner.invoke(app, ["evaluate", str(path), str(tmp_path / "test.parquet"), "--early"])
    assert r.exit_code == 0 and "accuracy after n readings" in r.stdout and "100%" in r.stdout
