"""A model carries its whole profile (TOML and hash): `-m model.onnx` alone is enough."""

from __future__ import annotations

import dataclasses
import json

import onnx
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.learn.defaults import default_model_path
from proprio_logs.learn.inference import load_model, open_model
from proprio_logs.learn.metadata import METADATA_KEY
from proprio_logs.profiles import load_profile, render_profile


def _rewrite(src, dst, **changes):
    proto = onnx.load(src)
    meta = json.loads(proto.metadata_props[0].value)
    meta.update(changes)
    proto.metadata_props[0].value = json.dumps(meta)
    onnx.save(proto, dst)
    return dst


def test_trained_model_embeds_the_profile(model_files, pepper):
    m = load_model(model_files["tcn"])
    assert m.metadata.profile_toml == pepper.text and m.profile == pepper and m.profile.hash == m.metadata.profile_hash


def test_model_of_an_unshipped_profile_needs_nothing_else(model_files, pepper, tmp_path):
    mine = dataclasses.replace(pepper, name="myrobot")
    f = _rewrite(model_files["tcn"], tmp_path / "mine.onnx", profile_name="myrobot", profile_hash=mine.hash,
                 profile_toml=render_profile(mine))
    m = open_model(f)
    assert m.profile.name == "myrobot" and m.profile.hash == mine.hash
    assert open_model(f, m.profile).profile == mine  # the same profile given explicitly passes the hash check
    bad = _rewrite(f, tmp_path / "bad.onnx", profile_hash="0" * 64)
    with pytest.raises(ModelError, match=r"^bad.onnx: its embedded profile 'myrobot' does not match the hash the model records"):
        load_model(bad)


def test_old_models_fall_back_to_the_shipped_profile_of_their_hash(model_files, pepper, tmp_path):
    shipped = default_model_path("pepper")
    assert shipped is not None and load_model(shipped).metadata.profile_toml == pepper.text  # retrained: it carries it
    before = _rewrite(model_files["tcn"], tmp_path / "before.onnx", profile_toml="")  # trained before profiles travelled
    assert load_model(before).metadata.profile_toml == "" and open_model(before).profile == pepper
    old = _rewrite(model_files["tcn"], tmp_path / "old.onnx", profile_toml="", profile_name="myrobot")
    with pytest.raises(ModelError, match=(
        r"^Model old.onnx names profile 'myrobot' \(hash [0-9a-f]{12}\) but does not carry it \(trained before models "
        r"embedded their profile\) and no shipped profile matches; pass --profile with the profile it was trained with\.$"
    )):
        open_model(old)
    with pytest.raises(ModelError, match=r"was trained for profile 'myrobot', not 'pepper'"):
        open_model(old, "pepper")


def test_metadata_key_holds_the_toml(model_files):
    props = {p.key: p.value for p in onnx.load(model_files["lstm-ref"]).metadata_props}
    assert "rate_hz = 10" in json.loads(props[METADATA_KEY])["profile_toml"]
    assert load_profile("pepper").hash == json.loads(props[METADATA_KEY])["profile_hash"]
