"""The body and arm model files' one writer and opener (`analyze.physical.linear_onnx`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from proprio_logs.analyze.physical.body_model import BodyMetadata, load_body_model
from proprio_logs.analyze.physical.joint_model import JointMetadata, load_joint_model
from proprio_logs.errors import ModelError

MODELS = Path(__file__).resolve().parents[3] / "models"


@pytest.mark.parametrize(
    ("load", "said"),
    [
        (load_body_model, "not a body model (no 'proprio_logs_body' metadata; classifiers go to -m)"),
        (load_joint_model, "not an arm model (no 'proprio_logs_joints' metadata)"),
    ],
)
def test_a_classifier_is_no_body_or_arm_model(load, said) -> None:
    with pytest.raises(ModelError, match=r"\(no ") as err:
        load(MODELS / "pepper.onnx")
    assert str(err.value) == f"pepper.onnx: {said}." and err.value.param == "body"


@pytest.mark.parametrize(("meta", "what"), [(BodyMetadata, "a body model"), (JointMetadata, "an arm model")])
def test_metadata_of_another_format_says_retrain(meta, what) -> None:
    with pytest.raises(ModelError) as err:
        meta.from_json('{"format_version": 99}', "f.onnx")
    assert str(err.value) == f"f.onnx: not {what} of format 1 (retrain it with this version)."
    with pytest.raises(ModelError, match="is not JSON"):
        meta.from_json("nope", "f.onnx")


@pytest.mark.parametrize(("name", "load"), [("pepper-body.onnx", load_body_model), ("nao-arms.onnx", load_joint_model)])
def test_a_shipped_file_saves_back_to_its_own_bytes(tmp_path: Path, name: str, load) -> None:
    out = load(MODELS / name).save(tmp_path / name)
    assert out.read_bytes() == (MODELS / name).read_bytes()
