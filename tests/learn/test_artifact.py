"""The ONNX artifact: torch and onnxruntime agree, the scaler is inside, metadata round-trips."""

from __future__ import annotations

import json

import numpy as np
import onnx
import pytest

from proprio_logs.learn import windows
from proprio_logs.learn.artifact import torch_proba
from proprio_logs.learn.inference import load_model
from proprio_logs.learn.metadata import METADATA_KEY

KINDS = ("lstm-ref", "tcn", "tcn-causal")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("batch", [1, 3, 257])
def test_torch_and_onnxruntime_agree(kind, batch, trained, model_files, frames):
    m = load_model(model_files[kind])
    x, _ = windows.windows(frames[2], m.metadata.attributes, m.metadata.window, m.metadata.mode)
    x = x[:batch]
    ref = torch_proba(trained[kind].model, x)
    got = m.predict_windows(x)
    assert got.shape == (batch, 7)
    np.testing.assert_allclose(got, ref, atol=1e-5, rtol=0)
    np.testing.assert_allclose(got.sum(axis=1), 1.0, atol=1e-5)


def test_scaler_is_folded_in_as_first_ops(model_files, trained):
    proto = onnx.load(model_files["tcn"])
    first = [n.op_type for n in proto.graph.node if n.op_type not in ("Constant",)][:2]
    assert first == ["Sub", "Div"]
    # raw, unscaled values go in: a constant row equal to the training mean maps to zero input
    mean = trained["tcn"].model.mean.numpy()
    assert np.isfinite(mean).all() and np.abs(mean).max() > 0.1  # raw-unit means, not 0


def test_metadata_round_trip(model_files, pepper, frames):
    proto = onnx.load(model_files["tcn-causal"])
    props = {p.key: p.value for p in proto.metadata_props}
    meta = json.loads(props[METADATA_KEY])
    assert meta["profile_name"] == "pepper" and meta["profile_hash"] == pepper.hash
    assert meta["attributes"] == list(pepper.attributes)
    assert meta["classes"] == list(pepper.classes)
    assert meta["rate_hz"] == 10.0 and meta["window"] == 31 and meta["causal"] is True and meta["mode"] == "causal"
    assert meta["kind"] == "tcn-causal"
    assert meta["training"]["recordings"] == ["syn1.mcap", "syn2.mcap"]
    assert "train_accuracy" in meta["metrics"]
    m = load_model(model_files["tcn-causal"], pepper)
    assert m.metadata.attributes == pepper.attributes and m.warnings == ()
    lstm = load_model(model_files["lstm-ref"]).metadata
    assert (lstm.window, lstm.causal) == (5, True)
    assert load_model(model_files["tcn"]).metadata.mode == "centred"


def test_training_is_reproducible(frames, pepper, trained):
    from proprio_logs.learn.train import train

    again = train(frames[:2], pepper, kind="lstm-ref", epochs=4, seed=0)
    a = trained["lstm-ref"].model.state_dict()
    b = again.model.state_dict()
    for k in a:
        assert np.array_equal(a[k].numpy(), b[k].numpy()), k
    assert [h.loss for h in again.history] == [h.loss for h in trained["lstm-ref"].history]


def test_lstm_ref_is_the_methods_network(trained, pepper):
    from torch import nn

    net = trained["lstm-ref"].model.net
    kinds = [type(m) for m in net.children()]
    assert kinds == [nn.LSTM, nn.BatchNorm1d, nn.LSTM, nn.BatchNorm1d, nn.Linear]
    assert net.lstm1.input_size == len(pepper.attributes) and net.lstm1.hidden_size == 32
    assert net.lstm2.hidden_size == 32 and net.fc.out_features == 7
    # the L1+L2(0.05) bias penalty is live
    assert float(net.penalty().detach()) > 0
    # 19.6k parameters as measured in FINDINGS (5 x 50 input)
    assert 19_000 < sum(p.numel() for p in net.parameters()) < 20_500
