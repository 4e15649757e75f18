"""Inference with onnxruntime: whole frames, step by step, and what loading refuses."""

from __future__ import annotations

import dataclasses

import numpy as np
import onnx
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.learn import windows
from proprio_logs.learn.inference import load_model
from proprio_logs.learn.metadata import METADATA_KEY
from proprio_logs.profiles import load_profile


def test_predict_marks_steps_without_a_full_window(model_files, frames, pepper):
    f = frames[2]
    m = load_model(model_files["tcn"], pepper)
    pred = m.predict(f, edges=False)  # the recording's edges from padded windows: test_inference_edges.py
    assert len(pred) == len(f) and pred.classes == pepper.classes
    _, idx = windows.windows(f, pepper.attributes, 31, "centred")
    assert np.array_equal(np.flatnonzero(pred.valid), idx)
    assert not pred.valid[:15].any() and not pred.valid[-15:].any() and pred.valid[15]
    assert np.isnan(pred.proba[~pred.valid]).all() and np.isfinite(pred.proba[pred.valid]).all()
    # the frame's sensor gap (3 invalid rows) blanks every window touching it
    gap = np.flatnonzero(~f.valid)
    assert not pred.valid[gap[0] - 15 : gap[-1] + 16].any()
    assert set(pred.predicted[~pred.valid]) == {"unknown"}
    assert pred.commanded == tuple(f.df["commanded"].to_list())


@pytest.mark.parametrize("kind", ["tcn", "tcn-causal"])
def test_sequence_pass_equals_the_window_by_window_pass(model_files, trained, frames, pepper, monkeypatch, kind):
    """A TCN's ``proba_seq`` output (one pass over the rows) gives every window's probabilities:
    the same as cutting the windows (the per-window path, forced) and as the torch model, across
    pass boundaries (SEQ_ROWS made small) and around the frame's sensor gap."""
    from proprio_logs.learn import inference
    from proprio_logs.learn.artifact import torch_proba

    f = frames[2]
    m = load_model(model_files[kind], pepper)
    assert m._sequence and "proba_seq" in {o.name for o in m._session.get_outputs()}
    monkeypatch.setattr(inference, "SEQ_ROWS", 97)
    seq = m.predict(f)
    monkeypatch.setattr(m, "_sequence", False)
    win = m.predict(f)
    assert np.array_equal(seq.valid, win.valid) and seq.valid.sum() > 1000
    np.testing.assert_allclose(seq.proba[seq.valid], win.proba[win.valid], rtol=0, atol=2e-6)
    assert np.isnan(seq.proba[~seq.valid]).all()
    X, idx = windows.windows(f, pepper.attributes, 31, m.metadata.mode)
    ref = torch_proba(trained[kind].model, X)
    np.testing.assert_allclose(seq.proba[idx], ref, rtol=0, atol=2e-6)


def test_the_lstm_has_no_sequence_output(model_files):
    m = load_model(model_files["lstm-ref"], load_profile("pepper"))
    assert not m._sequence


def test_stepper_matches_batch_prediction(model_files, frames, pepper):
    f = frames[2]
    m = load_model(model_files["tcn-causal"], pepper)
    batch = m.predict(f)
    st = m.stepper()
    x = f.matrix(m.metadata.attributes)
    valid = f.valid
    got = np.full_like(batch.proba, np.nan)
    for i in range(len(f)):
        p = st.push(x[i], bool(valid[i]))
        if p is not None:
            got[i] = p
    assert np.array_equal(np.isfinite(got[:, 0]), batch.valid)
    np.testing.assert_allclose(got[batch.valid], batch.proba[batch.valid], atol=1e-6)


def test_centred_model_has_no_stepper(model_files):
    with pytest.raises(ModelError, match=r"is centred \(it looks 15 steps ahead\) and cannot run step by step"):
        load_model(model_files["tcn"]).stepper()


def test_other_profile_is_refused(model_files):
    with pytest.raises(ModelError, match=r"was trained for profile 'pepper', not 'nao'; pass a model trained with --profile nao"):
        load_model(model_files["tcn"], load_profile("nao"))


def test_frame_of_other_profile_is_refused(model_files, frames):
    f = dataclasses.replace(frames[2], profile_name="nao")
    with pytest.raises(ModelError, match=r"trained for profile 'pepper', but the frame .* was fused with profile 'nao'"):
        load_model(model_files["tcn"]).predict(f)


def test_missing_attributes_are_named(model_files, pepper, tmp_path):
    import tomllib

    from proprio_logs.profiles import parse_profile

    raw = tomllib.loads(pepper.source and open(pepper.source).read() or "")
    raw["sensors"] = [s for s in raw["sensors"] if s["name"] != "current"]
    slim = parse_profile(raw, source="slim")
    with pytest.raises(ModelError, match=r"needs attributes that profile 'pepper' lacks: c_HeadPitch, c_HeadYaw, .* and 15 more; retrain"):
        load_model(model_files["tcn"], slim)


def test_changed_profile_hash_is_an_error_naming_both(model_files, pepper):
    edited = dataclasses.replace(pepper, description="edited")
    with pytest.raises(ModelError, match=(
        rf"^Profile 'pepper' from .*pepper.toml \(hash {edited.hash[:12]}\) is not the one model tcn.onnx was trained "
        rf"with \('pepper', hash {pepper.hash[:12]}\); drop --profile to use the model's own, or retrain"
    )):
        load_model(model_files["tcn"], edited)


def test_foreign_and_broken_files(model_files, tmp_path):
    proto = onnx.load(model_files["lstm-ref"])
    del proto.metadata_props[:]
    bare = tmp_path / "bare.onnx"
    onnx.save(proto, bare)
    with pytest.raises(ModelError, match=r"without proprio-logs metadata \(property 'proprio_logs'\)"):
        load_model(bare)
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(ModelError, match=r"junk.onnx is not a readable ONNX model"):
        load_model(junk)
    with pytest.raises(ModelError, match=r"does not exist; train one with 'proprio-logs train'"):
        load_model(tmp_path / "absent.onnx")
    entry = proto.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, '{"format_version": 1, "kind": "tcn"}'
    onnx.save(proto, bare)
    with pytest.raises(ModelError, match=r"model metadata lacks profile_name, profile_hash, attributes"):
        load_model(bare)


def test_wrong_window_shape(model_files):
    m = load_model(model_files["lstm-ref"])
    with pytest.raises(ModelError, match=r"takes windows of shape \(N, 5, 50\), got \(2, 4, 50\)"):
        m.predict_windows(np.zeros((2, 4, 50), np.float32))


def test_features_come_from_the_prediction_pass(model_files, frames, pepper):
    """``predict`` fetches the penultimate features in its own pass; ``features`` of that frame
    returns them (no second run), equal to a fresh computation, and another frame is computed."""
    m = load_model(model_files["tcn"], pepper)
    assert m._features
    f = frames[2]
    m.predict(f)
    memo = m.features(f)
    assert memo is m._memo[1]
    m._memo = None
    fresh = m.features(f)
    np.testing.assert_array_equal(np.isnan(memo), np.isnan(fresh))
    np.testing.assert_allclose(memo[~np.isnan(memo)], fresh[~np.isnan(fresh)], rtol=0, atol=1e-6)
    other = m.features(frames[1])
    assert other is not memo and other.shape[0] == len(frames[1])
