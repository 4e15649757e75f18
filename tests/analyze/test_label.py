"""Labelling simulated recordings: batch, online == batch, model choice, summary."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.analyze.label import summarize
from proprio_logs.api import label, open_recording
from proprio_logs.errors import ModelError

pytestmark = pytest.mark.slow


def _label(path, **how):
    return label(open_recording(path), **how)


def test_batch_labels_every_grid_step_with_default_model(sims, shipped) -> None:
    res = _label(sims["grip"])
    assert res.model_path == shipped / "pepper.onnx"
    p = res.predictions
    assert len(p) == len(res.frame) and p.proba.shape == (len(p), 7)
    assert np.array_equal(p.t_ns, res.frame.t_ns)
    assert set(p.predicted[~p.valid]) <= {"unknown"}
    assert np.isnan(p.proba[~p.valid]).all() and np.isfinite(p.proba[p.valid]).all()
    assert p.edge is not None and p.edge.sum() == 30  # the centred window's edges: from padded windows (issue 22)
    assert p.commanded is not None and set(p.commanded) == {"standing", "forward"}
    s = summarize(p)
    assert sum(s.seconds.values()) == pytest.approx(len(p) / 10.0)
    assert 0.0 <= s.agreement <= 1.0 and s.annotated_steps == int(p.valid.sum())


def test_online_equals_batch_with_the_same_causal_model(sims, shipped) -> None:
    causal = shipped / "pepper-causal.onnx"
    res = _label(sims["grip"], online=True)
    assert res.model_path == causal and res.online
    batch = _label(sims["grip"], model=causal)
    a, b = res.predictions, batch.predictions
    assert np.array_equal(a.t_ns, b.t_ns)
    assert np.array_equal(a.valid, b.valid)
    assert list(a.predicted) == list(b.predicted)
    np.testing.assert_allclose(a.proba[a.valid], b.proba[b.valid], atol=1e-5)
    assert a.commanded == b.commanded
    assert res.batch_agrees and res.batch_max_diff < 1e-5
    assert res.latency_ns is not None and len(res.latency_ns) == len(a) and (res.latency_ns > 0).all()
    stats = res.online_stats()
    assert stats is not None and stats["steps"] == len(a) and stats["batch_agrees"] is True
    assert stats["latency_median_us"] == pytest.approx(float(np.median(res.latency_ns)) / 1e3)
    assert stats["latency_max_us"] >= stats["latency_p99_us"] >= stats["latency_median_us"] > 0
    assert batch.online_stats() is None


def test_online_refuses_a_centred_model(sims, shipped) -> None:
    with pytest.raises(ModelError, match=r"is centred .* cannot run step by step; use a causal model"):
        _label(sims["grip"], model=shipped / "pepper.onnx", online=True)


def test_no_shipped_model_says_what_to_do(sims, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(tmp_path))
    with pytest.raises(ModelError, match=r"No shipped default model for profile 'pepper' .*pass --model"):
        _label(sims["grip"])
