"""Deviation kinds name base motion only where the profile says the classes are (issue 13, point 8)."""

from __future__ import annotations

import tomllib
from dataclasses import replace

import pytest

from proprio_logs.analyze.deviations import find_deviations
from proprio_logs.errors import ProfileError
from proprio_logs.ingest.profile_draft import _profile_dict, to_toml
from proprio_logs.profiles import load_profile
from proprio_logs.profiles.loader import parse_profile
from proprio_logs.profiles.render import render_profile

from ._synth import make_predictions

ARM = {"standing": "rest", "forward": "wave", "backward": "point", "left": "reach", "right": "grasp",
       "rotate_cw": "lift", "rotate_ccw": "push"}
CMD = [("standing", 5), ("forward", 8), ("standing", 5)]


def _arm_profile(**top: object) -> dict:
    d = tomllib.loads(load_profile("pepper").text)
    d["classes"] = list(ARM.values())
    d.pop("standing_class")
    return d | top


def _renamed(pred, names):  # type: ignore[no-untyped-def]
    return replace(pred, classes=tuple(names[c] for c in pred.classes), commanded=tuple(names[c] for c in pred.commanded),
                   model="synthetic")


def test_the_rest_class_is_optional() -> None:
    p = parse_profile(_arm_profile(standing_class=""))
    assert p.standing_class is None and p.motion_classes == frozenset()
    again = parse_profile(tomllib.loads(render_profile(p)))
    assert again.standing_class is None and again.hash == p.hash
    assert parse_profile(_arm_profile()).standing_class == "rest"  # default: the first class, as before
    with pytest.raises(ProfileError) as e:
        parse_profile(_arm_profile(standing_class="idle"))
    assert str(e.value) == (
        "Profile <dict>: 'standing_class' must be one of the classes ['rest', 'wave', 'point', 'reach', 'grasp', "
        "'lift', 'push'], or \"\" for none, got 'idle'."
    )


def test_shipped_profiles_are_base_motion_and_keep_their_hash() -> None:
    for name in ("pepper", "nao"):
        p = load_profile(name)
        assert p.standing_class == "standing" and p.motion_classes == frozenset(p.classes)


def test_arm_behaviours_disagree_without_base_words() -> None:
    # the drag of test_deviations, on an arm data set: 'point' while 'wave' was commanded, then 'rest'
    pr = [("standing", 5.2), ("forward", 3.8), ("backward", 1.2), ("forward", 3), ("standing", 4.8)]
    base = find_deviations(make_predictions(CMD, pr))
    assert [d.kind for d in base] == ["interference"]
    arm = parse_profile(_arm_profile())  # a rest class, but no twist: no base motion
    pred = _renamed(make_predictions(CMD, pr), ARM)
    (d,) = find_deviations(pred, standing=arm.standing_class, motion=arm.motion_classes)
    assert (d.commanded, d.observed, d.kind, d.start_ns) == ("wave", "point", "disagreement", base[0].start_ns)
    # the body at rest while an arm motion was commanded: no 'ignored-command' either
    pr = [("standing", 5.2), ("forward", 3.8), ("standing", 9)]
    (d,) = find_deviations(pred := _renamed(make_predictions(CMD, pr), ARM), standing="rest", motion=arm.motion_classes)
    assert (d.observed, d.kind) == ("rest", "disagreement")
    (d,) = find_deviations(pred, standing=None)
    assert d.kind == "disagreement"


def test_base_words_only_between_classes_the_twist_calls_base_motion() -> None:
    names = dict(ARM, forward="drive")  # one driving class, the others arm motions
    d = _arm_profile(standing_class="rest")
    d["classes"] = list(names.values())
    d["twist"] = {"drive": [1.0, 0.0, 0.0]}
    p = parse_profile(d)
    assert p.motion_classes == {"drive", "rest"}
    pr = [("standing", 5.2), ("forward", 3.8), ("standing", 9)]  # drive commanded, body at rest
    (dev,) = find_deviations(_renamed(make_predictions(CMD, pr), names), standing=p.standing_class, motion=p.motion_classes)
    assert (dev.commanded, dev.observed, dev.kind) == ("drive", "rest", "stalled")
    pr = [("standing", 5.2), ("forward", 3.8), ("backward", 4.2), ("standing", 4.8)]  # body 'point's (an arm class) while driving
    (dev,) = find_deviations(_renamed(make_predictions(CMD, pr), names), standing=p.standing_class, motion=p.motion_classes)
    assert (dev.observed, dev.kind) == ("point", "disagreement")


def test_profile_init_drafts_no_rest_class_for_classes_without_standing(tmp_path) -> None:  # type: ignore[no-untyped-def]
    js = {"name": "arm", "kind": "joint_state", "topic": "/joint_states", "field": "position", "names": ["a"],
          "prefix": "j_", "lo": [-1.0], "hi": [1.0]}
    text = to_toml(_profile_dict("arm", list(ARM.values()), [js], "/activity"), tmp_path / "r.mcap")
    assert 'standing_class = ""' in text
    assert parse_profile(tomllib.loads(text)).standing_class is None
    text = to_toml(_profile_dict("base", ["standing", "forward"], [js], "/activity"), tmp_path / "r.mcap")
    assert parse_profile(tomllib.loads(text)).standing_class == "standing"
