"""A model file is input like any other: its metadata is bounded and its graph must be the one the
metadata describes, checked when it is opened (issue 26, items 11 and 16). Each model here is a
shipped one copied and its metadata rewritten with onnx, as a damaged or altered file would be."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import onnx
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.fusion import fuse
from proprio_logs.ingest import open_recording
from proprio_logs.learn.defaults import default_model_path
from proprio_logs.learn.inference import load_model, open_model
from proprio_logs.learn.metadata import METADATA_KEY, ModelMetadata
from proprio_logs.learn.ood import STATS_KEY
from proprio_logs.learn.segments import open_segment_model

ROOT = Path(__file__).parents[2]
CLI = ROOT / ".venv" / "bin" / "proprio-logs"
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"


def _shipped(variant: str = "default") -> Path:
    path = default_model_path("pepper", variant)
    if path is None:
        pytest.skip(f"no shipped pepper {variant} model in models/")
    return path


def _rewrite(dst: Path, variant: str = "default", raw: dict[str, str] | None = None, **changes: object) -> Path:
    """A copy of the shipped Pepper model with metadata keys changed (``raw``: whole properties
    replaced by the given text)."""
    proto = onnx.load(_shipped(variant))
    props = {p.key: p for p in proto.metadata_props}
    meta = json.loads(props[METADATA_KEY].value)
    meta.update(changes)
    props[METADATA_KEY].value = json.dumps(meta)
    for key, text in (raw or {}).items():
        props[key].value = text
    onnx.save(proto, dst)
    return dst


def _refused(path: Path, *said: str) -> str:
    with pytest.raises(ModelError) as e:
        load_model(path)
    msg = str(e.value)
    assert e.value.param == "model", msg
    assert "\n" not in msg and len(msg) < 500, msg
    for s in said:
        assert s in msg, msg
    return msg


def test_shipped_models_pass_the_graph_check():
    for variant in ("default", "causal", "lstm-ref"):
        m = load_model(_shipped(variant))
        assert m.metadata.window in (5, 31)


def test_even_window_is_refused_not_an_index_error(tmp_path):
    """Window 30 on a TCN raised IndexError inside predict ("a bug")."""
    _refused(
        _rewrite(tmp_path / "even.onnx", window=30),
        "'window' must be an odd number of steps >= 3 for tcn",
        "got 30.",
    )


@pytest.mark.parametrize(("window", "said"), [(33, "spans windows of 31 steps"), (29, "does not run on one window")])
def test_tcn_window_is_checked_against_its_graph(tmp_path, window, said):
    """A TCN's rows axis takes any length: only a run shows its window. 33 would label every
    step from the wrong rows without a word; 29 failed mid-recording."""
    _refused(_rewrite(tmp_path / "w.onnx", window=window), said, f"metadata says windows of {window} steps")


def test_attributes_cut_short_are_refused(tmp_path):
    """Cut to 10, onnxruntime raised InvalidArgument at the first window."""
    meta = json.loads({p.key: p.value for p in onnx.load(_shipped()).metadata_props}[METADATA_KEY])
    _refused(_rewrite(tmp_path / "a.onnx", attributes=meta["attributes"][:10]), "its graph takes 50 attributes per step")


def test_classes_other_than_the_graph_gives_are_refused(tmp_path):
    meta = json.loads({p.key: p.value for p in onnx.load(_shipped()).metadata_props}[METADATA_KEY])
    _refused(_rewrite(tmp_path / "c.onnx", classes=meta["classes"][:5]), "its graph gives 7 class probabilities")


def test_lstm_window_is_read_from_its_fixed_input(tmp_path):
    _refused(_rewrite(tmp_path / "l.onnx", "lstm-ref", window=6), "its graph takes windows of 5 steps")


@pytest.mark.parametrize("rate", [float("nan"), float("inf"), 1e12, 1e-300, 100_000])
def test_rate_out_of_bounds_is_refused(tmp_path, rate):
    _refused(_rewrite(tmp_path / "r.onnx", rate_hz=rate), "'rate_hz' must be a grid rate from 0.001 to 1000 Hz")


@pytest.mark.parametrize(
    ("changes", "said"),
    [
        ({"kind": "transformer"}, "'kind' must be one of lstm-ref, tcn, tcn-causal, hausdorff-nn"),
        ({"causal": "no"}, "'causal' must be true or false, got 'no'."),
        ({"causal": True}, "'causal' must be false for a tcn model, got True."),
        ({"window": 20_001}, "'window' must be at most 10,001 steps"),
        ({"window": "31"}, "'window' must be a whole number of grid steps, got '31'."),
        ({"attributes": "j_HeadYaw"}, "'attributes' must be a list of 1 to 10,000 distinct names"),
        ({"classes": ["standing", "standing"]}, "'classes' must be a list of 1 to 10,000 distinct names"),
        ({"profile_name": "p" * 10_000}, "'profile_name' must be a string of 1 to 256 characters"),
        ({"format_version": "9" * 100_000}, "model format version '9999"),
    ],
)
def test_metadata_values_a_model_cannot_have(tmp_path, changes, said):
    _refused(_rewrite(tmp_path / "m.onnx", **changes), said)


def test_a_huge_list_is_not_quoted_whole(tmp_path):
    msg = _refused(_rewrite(tmp_path / "big.onnx", attributes=list(range(200_000))), "(200,000 items)")
    assert "[0, 1, 2, 3, ...]" in msg


@pytest.mark.parametrize("key", [METADATA_KEY, STATS_KEY])
def test_deep_json_is_refused_before_parsing(tmp_path, key):
    """json.loads raised RecursionError 100k deep (in the metadata and in the training statistics)."""
    deep = '{"a": ' + "[" * 100_000 + "]" * 100_000 + "}"
    _refused(_rewrite(tmp_path / "d.onnx", raw={key: deep}), f"metadata property '{key}' nests brackets 100,001 deep (at most 32)")


def test_metadata_json_alone_is_checked():
    """`ModelMetadata.from_json` bounds what it parses whoever calls it."""
    with pytest.raises(ModelError, match=r"is 10,000,001 characters long \(at most 10,000,000\)"):
        ModelMetadata.from_json(" " * 10_000_001)
    with pytest.raises(ModelError, match="is not JSON"):
        ModelMetadata.from_json('{"window": ' + "1" * 5000 + "}")


def test_a_model_that_passes_labels(tmp_path):
    """The checks refuse what is wrong, not the copy itself: rewritten unchanged, it labels."""
    m = load_model(_rewrite(tmp_path / "same.onnx"))
    prof = m.profile
    assert prof is not None
    res = m.predict(fuse(open_recording(SAMPLE, prof), prof))
    assert np.isfinite(res.proba[res.valid]).all() and res.valid.sum() > 100


def test_folder_device_and_fifo_are_no_models(tmp_path):
    with pytest.raises(ModelError, match=r"^Model \S+ is a folder, not a model file \(.onnx\); pass a .onnx model file\.$"):
        load_model(tmp_path)
    with pytest.raises(ModelError, match=r"^Model /dev/null is a character device, not a model file"):
        open_model("/dev/null")
    fifo = tmp_path / "m.onnx"
    os.mkfifo(fifo)
    with pytest.raises(ModelError, match=r"is a named pipe \(FIFO\), not a model file"):
        load_model(fifo)  # by stat: onnxruntime opening it would block
    with pytest.raises(ModelError, match=r"^Model /dev/null is a character device") as e:
        open_segment_model("/dev/null")
    assert e.value.param == "model"
    with pytest.raises(ModelError, match=r"^Model file \S+missing.onnx does not exist; train one with"):
        load_model(tmp_path / "missing.onnx")


def test_a_profile_name_never_opens_a_model_outside_the_models_folder(tmp_path, monkeypatch):
    """A profile's TOML names it; ``name = "../evil"`` opened ``models/../evil.onnx``."""
    models = tmp_path / "models"
    models.mkdir()
    shutil.copy(_shipped(), models / "mine.onnx")
    shutil.copy(_shipped(), tmp_path / "evil.onnx")
    (models / "linked.onnx").symlink_to(tmp_path / "evil.onnx")
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(models))
    assert default_model_path("mine") == models / "mine.onnx"
    for name in ("../evil", "..", "a/../../evil", "linked", "mine\x00"):
        assert default_model_path(name) is None, name


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PROPRIO_LOGS_DEBUG"} | {"COLUMNS": "200"}
    return subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=120, env=env)


@pytest.mark.skipif(not CLI.exists(), reason="needs the console script")
def test_cli_refuses_altered_models_in_one_line(tmp_path):
    fifo = tmp_path / "fifo.onnx"
    os.mkfifo(fifo)
    cases = [
        (_rewrite(tmp_path / "even.onnx", window=30), "'window' must be an odd number of steps"),
        (_rewrite(tmp_path / "cut.onnx", attributes=[f"j_{i}" for i in range(10)]), "its graph takes 50 attributes"),
        (_rewrite(tmp_path / "short.onnx", window=29), "its graph does not run on one window (InvalidArgument"),
        (Path("/dev/null"), "Model /dev/null is a character device, not a model file"),
        (fifo, "is a named pipe (FIFO), not a model file"),
    ]
    for model, said in cases:
        res = _cli("label", str(SAMPLE), "-m", str(model), "-o", str(tmp_path / "l.parquet"))
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and said in lines[0], res.stderr
        assert "This is a bug" not in res.stderr and "IndexError" not in res.stderr
    assert not (tmp_path / "l.parquet").exists()
