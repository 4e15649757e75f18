"""From nothing to a trained model on a robot that is not shipped, with `-m model.onnx` alone.

A synthetic arm (three joints at 30 Hz, an IMU at 50 Hz, behaviour annotations) written with the
project's writer; `profile init` (unedited), `train` (tiny), then `evaluate`, `label`,
`diff-control` and `view -o` from a folder that holds no profile file.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.writers import RecordingWriter

runner = CliRunner()

JOINTS = ("ArmYaw", "ArmLift", "Grip")
BEHAVIOURS = {  # class -> (offsets, amplitudes, Hz) of the three joints
    "rest": ((0.0, -0.5, 0.1), (0.01, 0.01, 0.01), 0.2),
    "wave": ((0.3, 0.8, 0.1), (0.6, 0.1, 0.0), 1.0),
    "reach": ((0.0, 0.4, 0.8), (0.05, 0.3, 0.2), 0.3),
    "polish": ((-0.4, 0.1, 0.5), (0.3, 0.3, 0.0), 2.0),
}


def write_arm(path: Path, seed: int, seconds: float = 80.0, extra_label: str | None = None,
              orientation: bool = True) -> Path:
    """A recording of the arm: a behaviour every 4 s on /arm/behaviour, sensors on /arm/*;
    ``orientation=False``: an IMU without an orientation estimate (zero quaternion, covariance -1)."""
    rng = np.random.default_rng(seed)
    t0 = 1_700_000_000_000_000_000
    names = list(BEHAVIOURS)
    plan = [names[k % len(names)] for k in range(int(seconds // 4))]
    rng.shuffle(plan)
    if extra_label is not None:
        plan[3] = extra_label  # a label that is no class of the drafted profile
    msgs: list[tuple[int, str, str, dict]] = []
    for k, lab in enumerate(plan):
        msgs.append((t0 + int(k * 4e9), "/arm/behaviour", "std_msgs/msg/String", {"data": lab}))

    def pose(t: float) -> tuple[np.ndarray, float]:
        lab = plan[min(int(t // 4), len(plan) - 1)]
        off, amp, hz = BEHAVIOURS.get(lab, BEHAVIOURS["rest"])
        w = 2 * np.pi * hz
        return np.array(off) + np.array(amp) * np.sin(w * t + np.arange(3)), w * amp[0]

    for t in np.arange(0, seconds, 1 / 30):
        q, _ = pose(t)
        msgs.append((t0 + int(t * 1e9), "/arm/joints", "sensor_msgs/msg/JointState",
                     {"name": list(JOINTS), "position": q + rng.normal(0, 0.005, 3)}))
    for t in np.arange(0, seconds, 1 / 50):
        _, wz = pose(t)
        msgs.append((t0 + int(t * 1e9), "/arm/imu", "sensor_msgs/msg/Imu", {
            "angular_velocity": {"x": 0.0, "y": 0.0, "z": wz * np.cos(t) + rng.normal(0, 0.01)},
            "linear_acceleration": {"x": rng.normal(0, 0.05), "y": 0.0, "z": 9.81},
            "orientation": {"w": 1.0 if orientation else 0.0, "x": 0.0, "y": 0.0, "z": 0.0},
            "orientation_covariance": [0.0 if orientation else -1.0] + [0.0] * 8,
        }))
    msgs.sort(key=lambda m: m[0])
    with RecordingWriter(path) as w:
        for t, topic, typ, msg in msgs:
            w.write(topic, typ, t, msg)
    return path


def _ok(res, *codes: int) -> str:
    assert res.exit_code in (codes or (0,)), res.output
    return res.output


def test_profile_init_train_evaluate_label_diff_view_with_the_model_alone(tmp_path, monkeypatch):
    data = tmp_path / "data"
    data.mkdir()
    recs = [write_arm(data / f"arm{k}.mcap", seed=k) for k in range(2)]
    test = write_arm(data / "arm_test.mcap", seed=7, extra_label="stretch")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)

    _ok(runner.invoke(app, ["profile", "init", str(recs[0]), "-o", str(data / "arm.toml")]))
    model = tmp_path / "arm.onnx"
    _ok(runner.invoke(app, ["train", *map(str, recs), "--profile", str(data / "arm.toml"), "--epochs", "4", "-o", str(model)]))
    (data / "arm.toml").unlink()  # from here on the model is all there is
    assert not list(work.iterdir())

    ev = json.loads(_ok(runner.invoke(app, ["evaluate", str(model), str(test), "--json"])))
    acc = ev["evaluation"]["all"]["accuracy"]
    assert acc > 0.8, ev["evaluation"]["all"]
    assert ev["evaluation"]["other_annotations_s"] == {"stretch": pytest.approx(4.0, abs=0.11)}

    text = _ok(runner.invoke(app, ["label", str(test), "-m", str(model), "-o", str(tmp_path / "l.parquet")]))
    agreement = float(re.search(r"agreement with the commanded activity: ([\d.]+)%", text).group(1))
    assert agreement == pytest.approx(100 * acc, abs=0.05)  # the same steps, the same number
    assert "not annotated: 4.0 s whose annotation is no class of the profile ('stretch' 4.0 s)" in text

    res = runner.invoke(app, ["diff-control", str(test), "-m", str(model), "--json"])
    _ok(res, 0, 1)
    assert all(d["commanded"] != "stretch" for d in json.loads(res.stdout))

    _ok(runner.invoke(app, ["view", str(test), "-m", str(model), "-o", str(tmp_path / "v.rrd")]))
    assert (tmp_path / "v.rrd").stat().st_size > 0
    assert not list(work.iterdir())  # nothing needed, nothing left in the working folder


def test_an_imu_without_orientation_is_caught_early(tmp_path, monkeypatch):
    rec = write_arm(tmp_path / "arm.mcap", seed=1, seconds=20, orientation=False)
    monkeypatch.chdir(tmp_path)
    _ok(runner.invoke(app, ["profile", "init", str(rec), "-o", "arm.toml"]))
    text = (tmp_path / "arm.toml").read_text()
    assert "ArmImuAngularVelocity" in text and "Orientation" not in text  # only what the recording fills
    info = json.loads(_ok(runner.invoke(app, ["info", str(rec), "--json"])))
    imu = next(t for t in info["topics"] if t["topic"] == "/arm/imu")
    assert imu["imu_fields"] == ["angular_velocity", "linear_acceleration"]
    # a hand-written profile that reads the orientation anyway: info and train name the cause
    (tmp_path / "bad.toml").write_text(text.replace(
        '{ field = "angular_velocity", name = "ArmImuAngularVelocity" }',
        '{ field = "angular_velocity", name = "ArmImuAngularVelocity" }, { field = "orientation", name = "ArmImuOrientation" }'))
    info = json.loads(_ok(runner.invoke(app, ["info", str(rec), "--json", "--profile", "bad.toml"])))
    assert info["warnings"] == [
        "Profile 'arm' IMU output 'ArmImuOrientation' reads orientation of /arm/imu, which the recording does not fill "
        "(orientation_covariance[0] = -1 or all zeros): every grid row would be invalid; remove that output."
    ]
    res = runner.invoke(app, ["train", str(rec), "--profile", "bad.toml", "--epochs", "1", "-o", "m.onnx"])
    assert res.exit_code == 2
    assert ("No training windows: ArmImuOrientationW, ArmImuOrientationX, ArmImuOrientationY, ArmImuOrientationZ have no "
            "value on any grid step") in " ".join(res.output.split())


def test_info_without_a_profile_shows_annotations_joints_and_imu_fields(tmp_path):
    rec = write_arm(tmp_path / "arm.mcap", seed=1, seconds=20)
    s = json.loads(_ok(runner.invoke(app, ["info", str(rec), "--json"])))
    assert s["profile"] is None and s["annotation_topic"] == "/arm/behaviour"
    assert set(s["annotations"]) <= set(BEHAVIOURS) and sum(s["annotations"].values()) == pytest.approx(20, abs=0.1)
    joints = next(t for t in s["topics"] if t["topic"] == "/arm/joints")
    assert joints["joints"] == list(JOINTS)
    text = _ok(runner.invoke(app, ["info", str(rec)]))
    assert "/arm/joints: joints ArmYaw, ArmLift, Grip" in text and "/arm/imu: fills angular_velocity, linear_acceleration, orientation" in text


def test_profile_init_ranges_have_a_margin(tmp_path):
    import tomllib

    from proprio_logs.ingest import open_recording
    from proprio_logs.ingest.profile_draft import MARGIN, draft_profile
    from proprio_logs.profiles import loads_profile

    rec = write_arm(tmp_path / "arm.mcap", seed=1, seconds=20)
    prof = loads_profile(draft_profile(rec))
    joint = prof.sensor("joint")
    v = open_recording(rec, prof).streams["joint"].values
    span = v.max(0) - v.min(0)
    np.testing.assert_allclose(joint.lo, v.min(0) - MARGIN * span, atol=2e-4)
    np.testing.assert_allclose(joint.hi, v.max(0) + MARGIN * span, atol=2e-4)
    assert tomllib.loads(prof.text)["rate_hz"] == 10
