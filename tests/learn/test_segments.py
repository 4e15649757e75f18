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
    # lda-prefix's scores reach 1e5 here (motions of 0.4 against noise of 0.02), which float32 keeps
    # to about 1e-2: where two classes still share their readings, the two runtimes' sums part by that
    tol = 1e-3 if kind == "lda-prefix" else 1e-4
    for n in (1, 4, 10, 20):
        onnx_p = m.predict_prefix(seqs[:5], n)
        with torch.no_grad():
            torch_p = res.model(torch.from_numpy(np.stack([s[:n] for s in seqs[:5]]))).numpy()
        assert np.abs(onnx_p - torch_p).max() < tol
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


def _nuisance_problem(seed: int = 0, per: int = 10, groups: int = 4, length: int = 4):
    """3 classes, 3 channels: reading 1 is noise alone, from reading 2 on class k adds 0.3 k to
    channel 0; every sequence also moves channels 0 and 1 by one common offset (sd 1), which only
    a covariance (small shrinkage) tells from the class: channel 0 less channel 1."""
    rng = np.random.default_rng(seed)
    m = 3 * per * groups
    y = np.tile(np.arange(3), per * groups)
    g = np.repeat(np.arange(groups), 3 * per)
    x = rng.normal(0.0, 0.05, (m, length, 3))
    x[:, :, :2] += rng.normal(0.0, 1.0, (m, 1, 1))
    x[:, 1:, 0] += 0.3 * y[:, None]
    return x, y, g


def test_lda_shrinkage_is_chosen_per_n_by_cross_validation() -> None:
    from proprio_logs.learn import segment_models as sm
    from proprio_logs.learn.segments import LDA_SHRINKAGES

    x, y, g = _nuisance_problem()
    acc = sm.lda_cv_accuracy(x, y, 3, g, LDA_SHRINKAGES, folds=7)
    assert acc.shape == (4, len(LDA_SHRINKAGES))
    # the eigendecomposition's scores are fit_lda's: brute-force leave-one-group-out at two shrinkages
    for j in (0, len(LDA_SHRINKAGES) - 1):
        hits = np.zeros(4)
        for k in range(4):
            tr, te = g != k, g == k
            w, b, c = sm.fit_lda(x[tr], y[tr], 3, shrinkage=LDA_SHRINKAGES[j])
            for n in range(1, 5):
                s = np.einsum("bnd,ndc->bc", (x[te] - c)[:, :n], w[n - 1, :n]) + b[n - 1]
                hits[n - 1] += (s.argmax(1) == y[te]).sum()
        assert np.allclose(acc[:, j], hits / len(x))
    chosen = sm.choose_shrinkage(acc, LDA_SHRINKAGES, len(x), 3)
    # reading 1 carries nothing: the heaviest shrinkage; from reading 2 the covariance must cancel the offset
    assert chosen[0] == max(LDA_SHRINKAGES) and acc[0].max() < 0.5
    assert all(chosen[1:] <= 0.1) and acc[1:, 0].min() > 0.95 and acc[1:, -1].max() < 0.7
    # per-n shrinkage in fit_lda: each n as if fitted alone with its own
    w, b, _ = sm.fit_lda(x, y, 3, shrinkage=chosen)
    w1, b1, _ = sm.fit_lda(x, y, 3, shrinkage=float(chosen[0]))
    assert np.allclose(w[0], w1[0]) and np.allclose(b[0], b1[0]) and not np.allclose(w[1], w1[1])


def test_lda_prefix_records_its_shrinkage_per_n(segment_files) -> None:
    lda = segment_files["lda-prefix"][0].metadata.training["lda"]
    assert len(lda["shrinkage"]) == len(lda["cv_accuracy"]) == L and set(lda["shrinkage"]) <= set(lda["grid"])
    assert lda["folds"] == 2  # leave-one-recording-out of the two training recordings
