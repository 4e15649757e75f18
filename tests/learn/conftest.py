"""Learn-stage fixtures: synthetic fused frames and small models trained once per session."""

from __future__ import annotations

from pathlib import Path

import pytest

from proprio_logs.learn.synthetic import synthetic_frame
from proprio_logs.profiles import load_profile


@pytest.fixture(scope="session")
def pepper():
    return load_profile("pepper")


@pytest.fixture(scope="session")
def frames(pepper):
    """Three synthetic Pepper frames (2 min each): two for training, one held out."""
    return [synthetic_frame(pepper, seed=s, n_steps=1200, source=f"syn{s}.mcap") for s in (1, 2, 3)]


@pytest.fixture(scope="session")
def trained(frames, pepper):
    """kind -> TrainResult of a short training run on frames[:2]."""
    from proprio_logs.learn.train import train

    return {
        kind: train(frames[:2], pepper, kind=kind, epochs=ep, seed=0)
        for kind, ep in (("lstm-ref", 4), ("tcn", 4), ("tcn-causal", 4))
    }


@pytest.fixture(scope="session")
def model_files(trained, tmp_path_factory) -> dict[str, Path]:
    from proprio_logs.learn.artifact import save_model

    d = tmp_path_factory.mktemp("models")
    return {k: save_model(r.model, r.metadata, d / f"{k}.onnx") for k, r in trained.items()}
