"""`proprio-logs info` and `proprio-logs profile init` through the real CLI."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.ingest import open_recording
from proprio_logs.profiles import load_profile
from proprio_logs.writers import RecordingWriter

from ._gen import T0, Readings

runner = CliRunner()


def test_info_json_shape(pepper_mcap: Path, readings: Readings) -> None:
    r = runner.invoke(app, ["info", "--json", str(pepper_mcap), str(pepper_mcap)])
    assert r.exit_code == 0, r.output
    docs = json.loads(r.stdout)  # one document: a list for several recordings, an object for one
    assert isinstance(docs, list) and len(docs) == 2 and docs[0] == docs[1]
    s = docs[0]
    assert list(s) == ["path", "format", "duration_s", "time_source", "topics", "annotations", "annotation_topic", "profile", "warnings"]
    assert s["format"] == "mcap-ros2" and s["profile"] == "pepper" and s["warnings"] == []
    joints = next(t for t in s["topics"] if t["topic"] == "/joint_states")
    assert joints == {"topic": "/joint_states", "type": "sensor_msgs/msg/JointState", "encoding": "cdr",
                      "count": len(readings.joint_t), "rate_hz": 50.0, "max_gap_s": 0.02, "clock": "header",
                      "joints": joints["joints"]}
    assert set(load_profile("pepper").sensor("joint").names) <= set(joints["joints"])  # in the message's order
    assert set(s["annotations"]) == set(readings.labels)
    assert abs(sum(s["annotations"].values()) - s["duration_s"]) < 0.05


def test_info_table_and_profile_warning(pepper_mcap: Path) -> None:
    r = runner.invoke(app, ["info", str(pepper_mcap), "--profile", "nao"])
    assert r.exit_code == 0, r.output
    assert "/imu/base" in r.stdout and "profile: nao" in r.stdout and "standing" in r.stdout
    assert "warning: Profile 'nao' sensor 'imu' reads /imu/torso, which this recording lacks." in r.output


def test_info_bad_input_is_one_line_exit_2(tmp_path: Path) -> None:
    r = runner.invoke(app, ["info", str(tmp_path / "missing.mcap")])
    assert r.exit_code == 2
    assert r.output.strip() == f"error: Recording {tmp_path / 'missing.mcap'} does not exist; check the path."
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"\x00" * 100)
    r = runner.invoke(app, ["info", str(junk)])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1 and "Traceback" not in r.output


def test_profile_init_drafts_a_profile_that_reads_the_recording(tmp_path: Path, pepper_mcap: Path) -> None:
    out = tmp_path / "robot.toml"
    r = runner.invoke(app, ["profile", "init", str(pepper_mcap), "-o", str(out), "--name", "robot"])
    assert r.exit_code == 0, r.output
    prof = load_profile(out)
    # wheel angles are no attribute, and these wheels' velocities are all zero: no wheel sensor (a turning
    # wheel's is drafted, tests/cli/test_profile.py)
    assert prof.name == "robot" and [s.name for s in prof.sensors] == ["joint", "imu", "current"]
    assert not any("Wheel" in n for n in prof.sensor("joint").names)
    assert prof.annotation is not None and prof.annotation.topic == "/activity/commanded"
    assert tomllib.loads(out.read_text())["sensors"][0]["topic"] == "/joint_states"
    rec = open_recording(pepper_mcap, prof)
    ref = open_recording(pepper_mcap, "pepper")
    for name in ("HeadYaw", "RHand"):
        np.testing.assert_array_equal(rec.streams["joint"].column(name), ref.streams["joint"].column(name))
    joint = prof.sensor("joint")
    assert all(lo <= v for lo, v in zip(joint.lo, np.nanmin(rec.streams["joint"].values, axis=0)))
    r = runner.invoke(app, ["profile", "init", str(pepper_mcap), "-o", str(out)])
    assert r.exit_code == 2 and "exists; pass --force to replace it." in r.output


def test_profile_init_without_sensor_topics(tmp_path: Path) -> None:
    path = tmp_path / "chat.mcap"
    with RecordingWriter(path) as w:
        w.write("/chatter", "std_msgs/msg/String", T0, {"data": "hi"})
        w.write("/activity/commanded", "std_msgs/msg/String", T0, {"data": "standing"})
        w.write("/activity/commanded", "std_msgs/msg/String", T0 + 10**9, {"data": "forward"})
    r = runner.invoke(app, ["profile", "init", str(path), "-o", str(tmp_path / "p.toml")])
    assert r.exit_code == 2
    assert f"No topic of {path} holds a reading to draft a sensor from (/chatter (a String topic" in r.output
    assert not (tmp_path / "p.toml").exists()


def test_profile_draft_with_its_own_classes_offers_a_twist_table() -> None:
    """Classes not named like the standard ones get a commented [twist] table to fill in; filled
    in, it loads as the profile's base twist for the physical cross-check."""
    from proprio_logs.ingest.profile_draft import _profile_dict, to_toml
    from proprio_logs.profiles.loader import parse_profile

    sensors = [{"name": "joint", "kind": "joint_state", "topic": "/joint_states", "field": "position",
                "names": ["a"], "prefix": "j_", "lo": [-1.0], "hi": [1.0]}]
    text = to_toml(_profile_dict("r", ["idle", "drive", "forward"], sensors, None), Path("x.mcap"))
    assert "# [twist]" in text and "# drive = [0.0, 0.0, 0.0]" in text and "# forward =" not in text
    filled = text.replace("# [twist]", "[twist]").replace("# idle = [0.0, 0.0, 0.0]", "idle = [0, 0, 0]").replace(
        "# drive = [0.0, 0.0, 0.0]", "drive = [1, 0, 0]")
    prof = parse_profile(tomllib.loads(filled))
    assert prof.base_twist == {"idle": (0.0, 0.0, 0.0), "drive": (1.0, 0.0, 0.0), "forward": (1.0, 0.0, 0.0)}
    std = to_toml(_profile_dict("r", ["standing", "forward"], sensors, None), Path("x.mcap"))
    assert "[twist]" not in std
