"""Analyze fixtures: short simulated Pepper recordings and small models trained once per session."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from proprio_logs.profiles import load_profile

SIMS = {"grip": ("interference", 12, "grip"), "slick": ("interference", 13, "slick")}


def force_onset(name: str, start_ns: int) -> float:
    """When the injected drag of sim ``name`` starts, seconds from the recording's ``start_ns``
    (the plan's time; the body's activity changes later, once the pull overcomes its wheels)."""
    from proprio_logs.sim.simulate import T0_NS, plan_scenario

    scenario, seed, floor = SIMS[name]
    _, plan = plan_scenario("pepper", scenario, seed, floor=floor)
    assert plan.drag is not None
    return (T0_NS + seed % 100_000 * 3_600_000_000_000 - start_ns) / 1e9 + plan.drag.t_s


@pytest.fixture(scope="session")
def pepper():
    return load_profile("pepper")


@pytest.fixture(scope="session")
def sims(tmp_path_factory) -> dict[str, Path]:
    """name -> recording: a 60 s ``script`` (training), an ``interference`` on each floor, a ``collision``."""
    pytest.importorskip("mujoco")
    from proprio_logs.sim.simulate import simulate

    d = tmp_path_factory.mktemp("sims")
    out = {
        "script": simulate("pepper", "script", 11, d / "script.mcap", duration_s=60.0).path,
        **{k: simulate("pepper", sc, seed, d / f"{k}.mcap", floor=fl).path for k, (sc, seed, fl) in SIMS.items()},
        "collision": simulate("pepper", "collision", 14, d / "collision.mcap").path,
    }
    return {k: Path(v) for k, v in out.items()}


@pytest.fixture(scope="session")
def models_dir(sims, pepper, tmp_path_factory) -> Path:
    """A models folder like the shipped one: ``pepper.onnx`` (centred TCN) and ``pepper-causal.onnx``
    (the causal reference LSTM), trained briefly on the 60 s script, and the shipped body model."""
    pytest.importorskip("torch")
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording
    from proprio_logs.learn.artifact import save_model
    from proprio_logs.learn.train import train

    frame = fuse(open_recording(sims["script"], pepper), pepper)
    d = tmp_path_factory.mktemp("models")
    for kind, name in (("tcn", "pepper.onnx"), ("lstm-ref", "pepper-causal.onnx")):
        r = train([frame], pepper, kind=kind, epochs=3, seed=0)
        save_model(r.model, r.metadata, d / name)
    shutil.copy(Path(__file__).resolve().parents[2] / "models" / "pepper-body.onnx", d)  # the shipped body model
    return d


@pytest.fixture()
def shipped(models_dir, monkeypatch) -> Path:
    """Make ``models_dir`` the shipped models folder for this test."""
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(models_dir))
    return models_dir
