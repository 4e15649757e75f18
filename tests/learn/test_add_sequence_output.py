"""tools/add_sequence_output.py: an old-format TCN file gains ``proba_seq``, weights and labels unchanged."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx

from proprio_logs.learn.artifact import to_onnx_bytes
from proprio_logs.learn.inference import load_model

TOOL = Path(__file__).resolve().parents[2] / "tools" / "add_sequence_output.py"


def _weights(path: Path) -> dict[str, bytes]:
    return {t.name: t.raw_data for t in onnx.load(str(path)).graph.initializer}


def test_old_tcn_file_gains_the_sequence_output(trained, frames, pepper, tmp_path):
    res = trained["tcn"]
    old = tmp_path / "old.onnx"
    old.write_bytes(to_onnx_bytes(res.model, res.metadata, input_axes={0: "batch"}))  # no proba_seq: the old export
    before = load_model(old, pepper)
    assert not before._sequence
    p_before = before.predict(frames[2])
    w_before = _weights(old)
    lstm = tmp_path / "lstm.onnx"
    lstm.write_bytes(to_onnx_bytes(trained["lstm-ref"].model, trained["lstm-ref"].metadata))
    lstm_bytes = lstm.read_bytes()

    run = subprocess.run([sys.executable, str(TOOL), str(old), str(lstm)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "old.onnx: proba_seq added" in run.stdout and "lstm.onnx: left as it is" in run.stdout
    assert lstm.read_bytes() == lstm_bytes
    after = load_model(old, pepper)
    assert after._sequence and after.metadata == before.metadata
    assert _weights(old) == w_before and len(w_before) >= 9  # 4 convs + fc, byte for byte
    p_after = after.predict(frames[2])
    assert np.array_equal(p_after.valid, p_before.valid)
    np.testing.assert_allclose(p_after.proba[p_after.valid], p_before.proba[p_before.valid], rtol=0, atol=2e-6)
    again = subprocess.run([sys.executable, str(TOOL), str(old)], capture_output=True, text=True)
    assert again.returncode == 0 and "left as it is" in again.stdout
