"""``train --augment``: the kind's registry recipe by default, plain (noise and offset) or
`augment.ROBUST` (plus gain and drop-out, the shipped models' recipe) when asked (issue 22)."""

from __future__ import annotations

import pytest

pytest.importorskip("torch")

from typer.testing import CliRunner  # noqa: E402

from proprio_logs.cli import app  # noqa: E402
from proprio_logs.errors import ModelError  # noqa: E402
from proprio_logs.fusion import write_frame  # noqa: E402
from proprio_logs.learn import load_model  # noqa: E402
from proprio_logs.learn.augment import ROBUST, Augmentation, as_augmentation, named_augmentation, plain  # noqa: E402
from proprio_logs.learn.kinds import model_kind  # noqa: E402
from proprio_logs.learn.synthetic import synthetic_frame  # noqa: E402


@pytest.fixture
def recordings(tmp_path, pepper) -> list[str]:
    paths = []
    for s in (1, 2):
        p = tmp_path / f"r{s}.parquet"
        write_frame(synthetic_frame(pepper, seed=s, n_steps=200, source=f"r{s}.mcap"), p)
        paths.append(str(p))
    return paths


def _augment(recordings: list[str], out, pepper, *extra: str) -> dict[str, float]:
    r = CliRunner().invoke(
        app,
        ["train", *recordings, "--profile", "pepper", "--kind", "tcn", "--epochs", "1", "-o", str(out), *extra],
    )
    assert r.exit_code == 0, r.output
    return load_model(out, pepper).metadata.training["augment"]


def test_augment_option_picks_the_recipe(tmp_path, recordings, pepper):
    default = _augment(recordings, tmp_path / "d.onnx", pepper)
    assert default == as_augmentation(model_kind("tcn").augment).as_dict()
    robust = _augment(recordings, tmp_path / "r.onnx", pepper, "--augment", "robust")
    assert robust == ROBUST.as_dict() and robust["group_drop"] > 0
    flat = _augment(recordings, tmp_path / "p.onnx", pepper, "--augment", "plain")
    assert flat == {"noise": 0.1, "offset": 0.3, "gain": 0.0, "attribute_drop": 0.0, "group_drop": 0.0}


def test_plain_keeps_only_noise_and_offset():
    assert plain(ROBUST) == Augmentation(noise=ROBUST.noise, offset=ROBUST.offset)
    assert plain((0.1, 0.3)) == Augmentation(0.1, 0.3) == as_augmentation((0.1, 0.3))
    assert not plain(model_kind("lstm-ref").augment).active
    assert named_augmentation("robust", (0.0, 0.0)) is ROBUST
    with pytest.raises(ModelError, match="one of plain, robust"):
        named_augmentation("strong", (0.1, 0.3))


def test_augment_refused_for_a_kind_without_one(tmp_path, recordings):
    r = CliRunner().invoke(
        app,
        ["train", *recordings, "--profile", "pepper", "--kind", "lda-prefix", "--augment", "robust",
         "-o", str(tmp_path / "m.onnx")],
    )
    assert r.exit_code != 0
    assert "drop --augment" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "m.onnx").exists()
