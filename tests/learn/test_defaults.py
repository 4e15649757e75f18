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


@pytest.mark.slow
def test_pepper_default_on_a_fresh_held_out_recording(tmp_path):
    """Measured, not read from metadata: a whole simulated script (5 min) with a seed no model
    was trained on. The issue's bar: the default labels at least 99% of all steps right,
    transitions included; lstm-ref lands near the method's 97% (within 7 points here: its causal
    0.5 s window pays at every start), and the default beats it most near transitions.
    """
    sim = pytest.importorskip("proprio_logs.sim")
    path, ref_path = default_model_path("pepper"), default_model_path("pepper", "lstm-ref")
    if path is None or ref_path is None:
        pytest.skip("no shipped pepper models")
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording
    from proprio_logs.learn.evaluate import evaluate

    profile = load_profile("pepper")
    res = sim.simulate("pepper", "script", 4242, tmp_path / "held_out.mcap")
    frame = fuse(open_recording(res.path, profile), profile)
    default, _ = evaluate(load_model(path, profile), [frame])
    ref, _ = evaluate(load_model(ref_path, profile), [frame])
    assert default.all.n > 3000
    assert default.all.accuracy >= 0.99
    assert default.core.accuracy >= 0.995
    assert 0.9712 - 0.07 <= ref.all.accuracy < default.all.accuracy - 0.03
    assert default.near is not None and ref.near is not None and default.near.accuracy > ref.near.accuracy + 0.1


def test_unknown_profile_or_variant(tmp_path, monkeypatch):
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(tmp_path))
    assert default_model_path("pepper") is None
    with pytest.raises(ValueError, match="variant must be one of default, causal, lstm-ref"):
        default_model_path("pepper", "gru")


@pytest.mark.slow
def test_pepper_default_on_another_robot_unit(tmp_path):
    """The shipped models learnt one simulated robot (unit 0), as the method did. On another
    unit (other IMU biases, current offsets, load) the default, trained with per-window offset
    augmentation, must still label 97% of steps; lstm-ref, which memorises the biases, drops."""
    sim = pytest.importorskip("proprio_logs.sim")
    path, ref_path = default_model_path("pepper"), default_model_path("pepper", "lstm-ref")
    if path is None or ref_path is None:
        pytest.skip("no shipped pepper models")
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording
    from proprio_logs.learn.evaluate import evaluate
    from proprio_logs.sim.params import Realism

    profile = load_profile("pepper")
    res = sim.simulate("pepper", "script", 5001, tmp_path / "unit1.mcap", realism=Realism(unit=1))
    frame = fuse(open_recording(res.path, profile), profile)
    default, _ = evaluate(load_model(path, profile), [frame])
    ref, _ = evaluate(load_model(ref_path, profile), [frame])
    assert default.all.accuracy >= 0.97 and default.core.accuracy >= 0.99
    assert ref.all.accuracy < default.all.accuracy - 0.05
