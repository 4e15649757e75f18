"""A profile as TOML text (what a model embeds) and unknown keys as errors."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from proprio_logs.errors import ProfileError
from proprio_logs.profiles import load_profile, loads_profile, parse_profile, profile_toml, render_profile


@pytest.mark.parametrize("name", ["pepper", "nao"])
def test_rendering_round_trips_the_hash(name):
    p = load_profile(name)
    assert profile_toml(p) == p.text  # a file's own text travels, comments included
    assert loads_profile(render_profile(p)).hash == p.hash
    edited = dataclasses.replace(p, name="myrobot", description='with "quotes"', twist=(("forward", (1.0, 0.0, 0.0)),))
    assert profile_toml(edited) != p.text  # the text no longer gives this profile: rendered
    assert loads_profile(profile_toml(edited)).hash == edited.hash


def test_unknown_keys_name_the_closest_valid_one():
    raw = tomllib.loads(load_profile("pepper").text)
    raw["max_gap_factr"] = 9
    with pytest.raises(ProfileError, match=r"^Profile x: unknown key 'max_gap_factr'; did you mean 'max_gap_factor'\? \(docs/profiles.md"):
        parse_profile(raw, source="x")
    raw = tomllib.loads(load_profile("pepper").text)
    raw["sensors"][0]["prefx"] = "j_"
    with pytest.raises(ProfileError, match=r"unknown key 'sensors\[0\]\.prefx'; did you mean 'prefix'\?"):
        parse_profile(raw, source="x")
    raw = tomllib.loads(load_profile("pepper").text)
    raw["sensors"][1]["outputs"][0]["cutoff"] = 1.0
    with pytest.raises(ProfileError, match=r"unknown key 'sensors\[1\]\.outputs\[0\]\.cutoff'; did you mean 'cutoff_hz'\?"):
        parse_profile(raw, source="x")
    raw = tomllib.loads(load_profile("pepper").text)
    raw["annotation"]["zzz"] = 1
    with pytest.raises(ProfileError, match=r"unknown key 'annotation\.zzz'; expected one of topic, field\."):
        parse_profile(raw, source="x")


def test_docs_name_every_profile_key():
    from pathlib import Path

    from proprio_logs.profiles import SENSOR_KINDS, loader
    from proprio_logs.profiles.kinds import kind_keys

    doc = (Path(__file__).parents[2] / "docs" / "profiles.md").read_text()
    sensor_keys = {k for kind in SENSOR_KINDS.names() for k in kind_keys(SENSOR_KINDS[kind])}
    keys = set(loader._TOP_KEYS) | sensor_keys | {"transform", "cutoff_hz"}
    assert [k for k in sorted(keys) if not any(f"`{s}`" in doc for s in (k, f"[{k}]", f"[[{k}]]"))] == []
