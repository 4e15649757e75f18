"""The shipped models in models/: loadable, matching their profiles, with held-out metrics."""

from __future__ import annotations

import pytest

from proprio_logs.learn import default_model_path, load_model
from proprio_logs.profiles import load_profile

EXPECT = {"default": ("tcn", False, 31), "causal": ("tcn-causal", True, 31), "lstm-ref": ("lstm-ref", True, 5)}


@pytest.mark.parametrize("robot", ["pepper", "nao"])
@pytest.mark.parametrize("variant", list(EXPECT))
def test_shipped_model(robot, variant):
    path = default_model_path(robot, variant)
    if path is None:
        pytest.skip(f"no shipped {robot} {variant} model (run tools/train_default_models.py)")
    profile = load_profile(robot)
    m = load_model(path, profile)
    kind, causal, window = EXPECT[variant]
    md = m.metadata
    assert (md.kind, md.causal, md.window) == (kind, causal, window)
    assert md.attributes == profile.attributes and md.classes == profile.classes
    held = md.metrics["held_out"]
    assert len(held["recordings"]) == 3 and not set(held["recordings"]) & set(md.training["recordings"])
    if causal:
        assert m.stepper() is not None


def test_pepper_default_meets_the_bar():
    path = default_model_path("pepper")
    if path is None:
        pytest.skip("no shipped pepper model")
    assert load_model(path).metadata.metrics["held_out"]["accuracy"] >= 0.99


def test_unknown_profile_or_variant(tmp_path, monkeypatch):
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(tmp_path))
    assert default_model_path("pepper") is None
    with pytest.raises(ValueError, match="variant must be one of default, causal, lstm-ref"):
        default_model_path("pepper", "gru")
