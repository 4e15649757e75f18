"""`train --window N` for every kind: the network spans exactly N steps and the model says so."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.learn.models import Tcn, tcn_dilations


@pytest.mark.parametrize("window", [3, 11, 31, 61])
def test_tcn_dilations_span_the_window(window):
    assert Tcn(4, 2, dilations=tcn_dilations(window)).window == window
    assert tcn_dilations(31) == (1, 2, 4, 8)


@pytest.mark.parametrize(("kind", "window"), [("lstm-ref", 10), ("tcn", 11), ("tcn-causal", 7)])
def test_train_with_another_window(frames, pepper, kind, window):
    from proprio_logs.learn.artifact import to_onnx_bytes
    from proprio_logs.learn.inference import model_from_bytes
    from proprio_logs.learn.train import train

    short = [f.__class__(**{**f.__dict__, "df": f.df.head(300)}) for f in frames[:2]]
    res = train(short, pepper, kind=kind, epochs=1, window=window)
    assert res.metadata.window == window
    m = model_from_bytes(to_onnx_bytes(res.model, res.metadata))
    pred = m.predict(short[0])
    assert pred.valid.sum() > 0 and np.isfinite(pred.proba[pred.valid]).all()


@pytest.mark.parametrize(("kind", "window", "message"), [
    ("tcn", 10, r"^window must be an odd number of steps >= 3 for tcn \(its convolutions span an odd number\), got 10\.$"),
    ("lstm-ref", 1, r"^window must be at least 2 steps for lstm-ref, got 1\.$"),
])
def test_bad_windows_are_refused(frames, pepper, kind, window, message):
    from proprio_logs.learn.train import train

    with pytest.raises(ModelError, match=message) as e:
        train(frames[:1], pepper, kind=kind, epochs=1, window=window)
    assert e.value.param == "window"  # the parameter at fault, which the CLI says as its flag


def test_cli_refuses_a_bad_window_before_reading(tmp_path):
    from typer.testing import CliRunner

    from proprio_logs.cli import app

    res = CliRunner().invoke(app, ["train", "sample_logs/pepper_interference.mcap", "-p", "pepper", "--window", "8",
                                   "-o", str(tmp_path / "m.onnx")])
    assert res.exit_code == 2 and "--window must be an odd number of steps >= 3 for tcn" in res.output
