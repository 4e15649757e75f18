"""`proprio-logs profile init REC...` drafts a profile that trains unedited on real recordings (issue 22).

Recordings of the robots the issue names, written with the project's writer (a wheeled robot's
terrain runs, an industrial arm at 1 Hz, an assembly arm with a wrist force/torque sensor, a
Baxter bag of a custom endpoint type), a labelled copy made by `label -o`, a recording without
annotations; each drafted through the CLI, checked for what it chose and why, and (the slow ones)
trained on unedited. Then the real bags in ../shared.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import ProfileError
from proprio_logs.ingest import open_recording
from proprio_logs.ingest.formats import open_source
from proprio_logs.ingest.profile_draft import _nice_floor, draft, grid_rate, survey
from proprio_logs.profiles import load_profile
from proprio_logs.writers import RecordingWriter, to_builtin

runner = CliRunner()
T0 = 1_700_000_000_000_000_000
ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
TERRAINS = ("grass", "gravel", "asphalt", "sand", "tiles")


def _ok(res: Any, *codes: int) -> str:
    assert res.exit_code in (codes or (0,)), res.output
    return res.output


def _init(*args: str) -> tuple[str, dict]:
    """``profile init ARGS --json``: stdout's document and the whole output."""
    res = runner.invoke(app, ["profile", "init", *args, "--json"])
    _ok(res)
    return res.output, json.loads(res.stdout)


def _lines(doc: dict) -> dict[str, str]:
    return {t["topic"]: t["what"] for t in doc["topics"]}


def _write(path: Path, msgs: list[tuple[int, str, str, dict]], **kw: Any) -> Path:
    msgs.sort(key=lambda m: m[0])
    with RecordingWriter(path, **kw) as w:
        for t, topic, typ, msg in msgs:
            w.write(topic, typ, t, msg)
    return path


def write_terrain_run(path: Path, terrain: str, seed: int, seconds: float = 24.0) -> Path:
    """A wheeled outdoor robot on one terrain: an IMU at 100 Hz without an orientation estimate,
    four wheels' velocities and currents at 6.5 Hz (no positions), one label for the whole run."""
    rng = np.random.default_rng(seed)
    k = TERRAINS.index(terrain)
    rough, drag = 0.05 + 0.15 * k, 1.0 + 0.4 * k
    msgs: list[tuple[int, str, str, dict]] = [(T0, "/activity/commanded", "std_msgs/msg/String", {"data": terrain})]
    for t in np.arange(0, seconds, 0.01):
        msgs.append((T0 + int(t * 1e9), "/imu/data", "sensor_msgs/msg/Imu", {
            "angular_velocity": dict(zip("xyz", rng.normal(0, rough, 3))),
            "linear_acceleration": dict(zip("xyz", rng.normal(0, rough, 3) + [0, 0, 9.81])),
            "orientation": {"w": 0.0, "x": 0.0, "y": 0.0, "z": 0.0},
            "orientation_covariance": [-1.0] + [0.0] * 8,
        }))
    for t in np.arange(0, seconds, 1 / 6.5):
        speed = 2.0 + 0.2 * np.sin(t) + rng.normal(0, 0.05, 4)
        msgs.append((T0 + int(t * 1e9), "/wheel_states", "sensor_msgs/msg/JointState", {
            "name": ["front_left", "front_right", "rear_left", "rear_right"],
            "velocity": speed, "effort": drag * speed / 2 + rng.normal(0, 0.05, 4),
        }))
    return _write(path, msgs)


def write_industrial_arm(path: Path, seed: int, seconds: int = 300) -> Path:
    """An industrial arm at ~1 Hz: joint currents and speeds (a JointState with effort and
    velocity, no positions), a gripper's current, and rare status labels (~7.5% of the time)."""
    rng = np.random.default_rng(seed)
    joints = [f"axis_{i}" for i in range(1, 7)]
    msgs: list[tuple[int, str, str, dict]] = []
    t, status = 0.0, ""
    while t < seconds:
        want = "protective_stop" if 120 <= t < 131 else "grip_lost" if 240 <= t < 251 else "running"
        if want != status:
            status = want
            msgs.append((T0 + int(t * 1e9), "/activity/commanded", "std_msgs/msg/String", {"data": status}))
        moving = 0.0 if status == "protective_stop" else 1.0
        msgs.append((T0 + int(t * 1e9), "/joint_states", "sensor_msgs/msg/JointState", {
            "name": joints,
            "velocity": moving * np.sin(0.1 * t + np.arange(6)) + rng.normal(0, 0.01, 6),
            "effort": 2.0 + moving * np.cos(0.1 * t + np.arange(6)) + rng.normal(0, 0.05, 6),
        }))
        grip = 0.1 if status == "grip_lost" else 0.8
        msgs.append((T0 + int(t * 1e9) + 1000, "/gripper/joint_states", "sensor_msgs/msg/JointState", {
            "name": ["finger"], "effort": [grip + rng.normal(0, 0.02)],
        }))
        t += 1.0 + rng.uniform(-0.03, 0.03)
    return _write(path, msgs)


PHASES = ("approach", "insert", "screw", "retract")


def write_assembly(path: Path, seed: int, seconds: float = 24.0) -> Path:
    """An arm's assembly phases with joint positions and a wrist force/torque sensor at 200 Hz."""
    rng = np.random.default_rng(seed)
    plan = [PHASES[(k + seed) % 4] for k in range(int(seconds // 3))]
    msgs: list[tuple[int, str, str, dict]] = [
        (T0 + int(k * 3e9), "/activity/commanded", "std_msgs/msg/String", {"data": lab}) for k, lab in enumerate(plan)
    ]
    for t in np.arange(0, seconds, 0.005):
        k = PHASES.index(plan[min(int(t // 3), len(plan) - 1)])
        msgs.append((T0 + int(t * 1e9), "/arm/joint_states", "sensor_msgs/msg/JointState", {
            "name": ["shoulder", "elbow", "wrist"], "position": 0.3 * k + 0.1 * np.sin(t + np.arange(3)) + rng.normal(0, 0.002, 3),
        }))
        force = [0.0, 0.0, 5.0 * k] + rng.normal(0, 0.2, 3)
        msgs.append((T0 + int(t * 1e9), "/wrist/ft", "geometry_msgs/msg/WrenchStamped", {
            "wrench": {"force": dict(zip("xyz", force)), "torque": dict(zip("xyz", rng.normal(0, 0.05, 3) + [0, 0, 0.2 * k]))},
        }))
    return _write(path, msgs)


ENDPOINT = "baxter_core_msgs/msg/EndpointState"
ENDPOINT_DEF = "std_msgs/Header header\ngeometry_msgs/Pose pose\ngeometry_msgs/Twist twist\ngeometry_msgs/Wrench wrench\n"


def write_baxter(path: Path, seed: int, seconds: float = 24.0) -> Path:
    """A Baxter bag (ROS 1) with only a WrenchStamped and its custom endpoint-state type, and labels."""
    rng = np.random.default_rng(seed)
    plan = [("reach", "grasp", "lift")[(k + seed) % 3] for k in range(int(seconds // 4))]
    msgs: list[tuple[int, str, str, dict]] = [
        (T0 + int(k * 4e9), "/activity/commanded", "std_msgs/msg/String", {"data": lab}) for k, lab in enumerate(plan)
    ]
    for t in np.arange(0, seconds, 0.02):
        k = ("reach", "grasp", "lift").index(plan[min(int(t // 4), len(plan) - 1)])
        msgs.append((T0 + int(t * 1e9), "/robot/limb/left/endpoint_state", ENDPOINT, {
            "pose": {"position": {"x": 0.5 + 0.1 * k, "y": 0.1 * np.sin(t), "z": 0.2 * k}, "orientation": {"w": 1.0}},
            "twist": {"linear": dict(zip("xyz", rng.normal(0, 0.01, 3) + [0.05 * k, 0, 0]))},
            "wrench": {"force": dict(zip("xyz", rng.normal(0, 0.1, 3) + [0, 0, 3.0 * k]))},
        }))
        msgs.append((T0 + int(t * 1e9), "/robot/ft/left", "geometry_msgs/msg/WrenchStamped", {
            "wrench": {"force": dict(zip("xyz", rng.normal(0, 0.1, 3) + [0, 0, 3.0 * k])),
                       "torque": dict(zip("xyz", rng.normal(0, 0.02, 3)))},
        }))
    return _write(path, msgs, format="bag", types={ENDPOINT: ENDPOINT_DEF})


def _train(tmp: Path, toml: Path, recs: list[Path]) -> Path:
    model = tmp / f"{toml.stem}.onnx"
    _ok(runner.invoke(app, ["train", *map(str, recs), "--profile", str(toml), "--epochs", "1", "-o", str(model)]))
    assert model.stat().st_size > 0
    return model


@pytest.fixture(scope="module")
def terrain(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("terrain")
    for k, terrain in enumerate(TERRAINS):
        write_terrain_run(folder / f"run_{k}_{terrain}.mcap", terrain, seed=k)
    return folder


def test_terrain_runs_a_run_label_is_a_class_and_wheels_are_a_wheel_sensor(terrain: Path, tmp_path: Path) -> None:
    toml = tmp_path / "rover.toml"
    _, doc = _init(str(terrain), "-o", str(toml))  # a folder: every run in it
    prof = load_profile(toml)
    assert prof.classes == TERRAINS and prof.standing_class is None  # the runs' labels, no "standing"
    assert [s.name for s in prof.sensors] == ["wheel", "imu", "effort"]
    wheel = prof.sensor("wheel")
    assert (wheel.kind, wheel.field, wheel.names) == ("joint_state", "velocity", ("front_left", "front_right", "rear_left", "rear_right"))
    assert prof.sensor("effort").field == "effort"
    imu = prof.sensor("imu")
    assert [o.field for o in imu.outputs] == ["angular_velocity", "linear_acceleration", "linear_acceleration"]
    assert prof.rate_hz == 5  # the wheels' 6.5 Hz, rounded down: no grid step between two wheel readings
    assert imu.resample == "mean" and wheel.resample == "interp"  # 100 Hz is 20x the grid: averaged per step
    assert imu.summary is not None and wheel.summary is None  # ... and summarised: what lies above 2.5 Hz
    assert imu.summary.window_s == 1.6 and imu.summary.bands_hz[0] == 2.5 and imu.summary.bands_hz[-1] == 50.0
    assert len(imu.attributes) == len(imu.value_attributes) * (1 + 3 + 4)
    lines = _lines(doc)
    assert set(lines) == {"/activity/commanded", "/imu/data", "/wheel_states"}
    assert lines["/activity/commanded"].startswith("annotation: grass 24.0 s, gravel 24.0 s")
    assert "orientation (not estimated in every recording" in lines["/imu/data"]
    assert 'resample = "mean" (100 Hz >= 10x the 5 Hz grid' in lines["/imu/data"]
    assert "summary over 1.6 s (100 Hz >= 5x the grid: rms, std, range and 4 band energies" in lines["/imu/data"]
    assert "wheels: on a topic named *wheel*" in lines["/wheel_states"]
    assert doc["rate_rule"].startswith("rate_hz = 5: the slowest sensor, 'wheel', reads at 6.5 Hz")
    table = _ok(runner.invoke(app, ["profile", "init", str(terrain), "-o", str(toml), "--force"])).splitlines()
    assert [ln.split(" (")[0] for ln in table[:3]] == ["/activity/commanded", "/imu/data", "/wheel_states"]
    assert table[1].startswith("/imu/data (sensor_msgs/msg/Imu, 100 Hz): sensor 'imu' (imu: angular_velocity, ")
    assert table[3] == doc["rate_rule"] and table[-1].startswith(f"wrote {toml}")
    # ranges over every run: the roughest terrain's readings are inside the drafted range
    rec = open_recording(terrain / "run_4_tiles.mcap", prof)
    assert (rec.streams["effort"].values.max(0) < np.array(prof.sensor("effort").hi)).all()


@pytest.mark.slow
def test_terrain_draft_trains_unedited(terrain: Path, tmp_path: Path) -> None:
    toml = tmp_path / "rover.toml"
    _init(str(terrain / "run_*.mcap"), "-o", str(toml))  # a glob
    _train(tmp_path, toml, sorted(terrain.glob("*.mcap")))


@pytest.fixture(scope="module")
def arm(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("arm")
    return [write_industrial_arm(folder / f"cell{k}.mcap", seed=k) for k in range(2)]


def test_industrial_arm_at_1_hz_speeds_kept_gripper_named_apart(arm: list[Path], tmp_path: Path) -> None:
    toml = tmp_path / "cell.toml"
    text, doc = _init(*map(str, arm), "-o", str(toml))
    prof = load_profile(toml)
    assert prof.rate_hz == 1  # ~1 Hz data: a 1 Hz grid, said with its rule
    assert re.search(r"'velocity', reads at (0\.9\d+|1\.0\d*|1) Hz", doc["rate_rule"]), doc["rate_rule"]
    assert any("spans N x 1 s" in n for n in doc["notes"])
    assert prof.classes == ("running", "protective_stop", "grip_lost") and prof.standing_class is None
    assert [(s.name, s.topic, getattr(s, "field", "")) for s in prof.sensors] == [
        ("velocity", "/joint_states", "velocity"),  # the speeds, which a JointState without positions still has
        ("gripper_effort", "/gripper/joint_states", "effort"),  # the gripper's topic is not called "current"
        ("effort", "/joint_states", "effort"),
    ]
    assert prof.sensor("gripper_effort").attributes == ("gripper_e_finger",)
    assert set(_lines(doc)) == {"/activity/commanded", "/joint_states", "/gripper/joint_states"}
    assert re.fullmatch(r"annotation: running 5\d\d\.\d s, protective_stop 2\d\.\d s, grip_lost 2\d\.\d s",
                        _lines(doc)["/activity/commanded"])  # ~7.5% of the time rare, as the arm's status flags


@pytest.mark.slow
def test_industrial_arm_draft_trains_unedited(arm: list[Path], tmp_path: Path) -> None:
    toml = tmp_path / "cell.toml"
    _init(*map(str, arm), "-o", str(toml))
    _train(tmp_path, toml, arm)


@pytest.fixture(scope="module")
def assembly(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("assembly")
    return [write_assembly(folder / f"asm{k}.mcap", seed=k) for k in range(2)]


def test_assembly_wrench_is_a_fields_sensor_averaged_per_step(assembly: list[Path], tmp_path: Path) -> None:
    toml = tmp_path / "asm.toml"
    _, doc = _init(*map(str, assembly), "-o", str(toml))
    prof = load_profile(toml)
    assert prof.rate_hz == 10  # 200 Hz sensors: the grid stops at the method's 10 Hz ...
    assert {s.name: s.resample for s in prof.sensors} == {"joint": "mean", "wrench": "mean"}  # ... and averages them
    wrench = prof.sensor("wrench")
    assert wrench.kind == "fields" and wrench.paths == tuple(
        f"wrench.{p}.{c}" for p in ("force", "torque") for c in "xyz")
    assert wrench.names[0] == "WristFtWrenchForceX"
    assert "sensor 'wrench' (fields: 6 fields: wrench.force.x" in _lines(doc)["/wrist/ft"]
    assert prof.classes == ("approach", "insert", "screw", "retract")


@pytest.mark.slow
def test_assembly_and_baxter_drafts_train_unedited(assembly: list[Path], tmp_path: Path) -> None:
    toml = tmp_path / "asm.toml"
    _init(*map(str, assembly), "-o", str(toml))
    _train(tmp_path, toml, assembly)
    bags = [write_baxter(tmp_path / f"baxter{k}.bag", seed=k) for k in range(2)]
    _init(*map(str, bags), "-o", str(tmp_path / "baxter.toml"))
    _train(tmp_path, tmp_path / "baxter.toml", bags)


def test_baxter_bag_of_wrench_and_custom_endpoint_state(tmp_path: Path) -> None:
    bags = [write_baxter(tmp_path / f"baxter{k}.bag", seed=k) for k in range(2)]
    _, doc = _init(*map(str, bags), "-o", str(tmp_path / "baxter.toml"))
    prof = load_profile(tmp_path / "baxter.toml")
    assert [s.name for s in prof.sensors] == ["wrench", "robot_limb_left_endpoint_state"]  # by topic
    ep = prof.sensor("robot_limb_left_endpoint_state")
    # what varies: position x, y, z, twist.linear, wrench.force; the constant orientation and zeros are left out
    assert ep.paths == ("pose.position.x", "pose.position.y", "pose.position.z", "twist.linear.x", "twist.linear.y",
                        "twist.linear.z", "wrench.force.x", "wrench.force.y", "wrench.force.z")
    assert "pose.orientation.x, pose.orientation.y" in _lines(doc)["/robot/limb/left/endpoint_state"]
    assert "(constant over all recordings)" in _lines(doc)["/robot/limb/left/endpoint_state"]
    rec = open_recording(bags[0], prof)
    assert rec.meta.format == "bag" and len(rec.streams["wrench"]) == 1200


def test_label_copy_never_drafts_the_models_own_output(tmp_path: Path) -> None:
    copy = tmp_path / "labelled.mcap"
    _ok(runner.invoke(app, ["label", str(SAMPLE), "-o", str(copy)]))
    text, doc = _init(str(copy), "-o", str(tmp_path / "p.toml"))
    lines = _lines(doc)
    for t in ("/activity/predicted", "/activity/probabilities", "/activity/deviation"):
        if t in lines:
            assert lines[t].startswith("skipped: written by `proprio-logs label`"), lines[t]
    assert "/activity/probabilities" in lines
    assert lines["/ground_truth/twist"].startswith("skipped: the simulator's ground truth")
    prof = load_profile(tmp_path / "p.toml")
    assert prof.annotation is not None and prof.annotation.topic == "/activity/commanded"
    assert not any(s.topic.startswith(("/activity", "/ground_truth")) for s in prof.sensors)
    assert [s.name for s in prof.sensors] == ["joint", "wheel", "velocity", "imu", "current"]


@pytest.mark.slow
def test_label_copy_draft_trains_unedited(tmp_path: Path) -> None:
    copy = tmp_path / "labelled.mcap"
    _ok(runner.invoke(app, ["label", str(SAMPLE), "-o", str(copy)]))
    _init(str(copy), "-o", str(tmp_path / "copy.toml"))
    _train(tmp_path, tmp_path / "copy.toml", [copy])


def test_no_annotation_topic_says_how_to_add_one(tmp_path: Path) -> None:
    rec = tmp_path / "plain.mcap"
    msgs: list[tuple[int, str, str, dict]] = [
        (T0 + int(t * 1e9), "/joint_states", "sensor_msgs/msg/JointState", {"name": ["a"], "position": [np.sin(t)]})
        for t in np.arange(0, 10, 0.05)
    ]
    msgs += [(T0 + k * 10**9, "/events", "std_msgs/msg/String", {"data": lab}) for k, lab in enumerate(("walk", "sit", "stand"))]
    msgs += [(T0 + k * 10**9, "/chatter", "std_msgs/msg/String", {"data": f"hello {k}"}) for k in range(5)]
    _write(rec, msgs)
    res = runner.invoke(app, ["profile", "init", str(rec), "-o", str(tmp_path / "p.toml")])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1 and "Traceback" not in res.output
    said = " ".join(res.output.split())
    assert said.startswith("error: --annotation: none of the recordings has a topic of activity labels")
    assert "/chatter (every message a new value (such as 'hello 0')" in said and "/events (" in said
    assert "Record the activity as std_msgs/String on /activity/commanded" in said and "--annotation TOPIC" in said
    assert not (tmp_path / "p.toml").exists()
    _, doc = _init(str(rec), "--annotation", "/events", "-o", str(tmp_path / "p.toml"))  # named: taken as it is
    assert doc["classes"] == ["walk", "sit", "stand"] and doc["annotation"] == "/events"
    assert _lines(doc)["/chatter"] == "a String topic, not the annotation (/events is)"


def test_one_activity_is_no_profile_and_a_missing_topic_is_named(tmp_path: Path) -> None:
    rec = write_terrain_run(tmp_path / "one.mcap", "grass", seed=0, seconds=3)
    with pytest.raises(ProfileError, match=r"^Annotation topic /activity/commanded holds one activity, 'grass', over the "
                                           r"recording given; .* give recordings of at least one other activity too"):
        draft([rec])
    res = runner.invoke(app, ["profile", "init", str(rec), "--annotation", "/labels", "-o", str(tmp_path / "p.toml")])
    assert res.exit_code == 2 and "--annotation topic /labels is in none of the recordings" in res.output


def test_advice_of_label_is_what_profile_init_does(tmp_path: Path) -> None:
    """`label` on a recording no shipped profile matches advises `profile init REC`: on the Baxter
    bag (WrenchStamped and a custom type, which it refused before) that command now works."""
    bag = write_baxter(tmp_path / "baxter.bag", seed=0)
    res = runner.invoke(app, ["label", str(bag)])
    assert res.exit_code == 2
    advised = re.search(r"start one with `proprio-logs (profile init [^`]+)`", " ".join(res.output.split()))
    assert advised is not None, res.output
    _ok(runner.invoke(app, [*advised.group(1).split(), "-o", str(tmp_path / "b.toml")]))
    assert load_profile(tmp_path / "b.toml").classes == ("reach", "grasp", "lift")


def test_unbounded_joint_becomes_a_wheel_and_without_velocity_is_left_out(tmp_path: Path) -> None:
    """A joint not named like a wheel whose angle spans more than a turn is a wheel too; without
    a velocity it is left out rather than scaled over one recording's angles."""
    for with_v in (True, False):
        rec = tmp_path / f"roller{with_v}.mcap"
        msgs: list[tuple[int, str, str, dict]] = [
            (T0 + int(t * 1e9), "/joint_states", "sensor_msgs/msg/JointState", {
                "name": ["Arm", "Roller"], "position": [0.5 * np.sin(t), 3.0 * t],
                **({"velocity": [0.5 * np.cos(t), 3.0 + 0.1 * np.sin(t)]} if with_v else {})})
            for t in np.arange(0, 10, 0.05)
        ]
        msgs += [(T0 + k * 5 * 10**9, "/activity/commanded", "std_msgs/msg/String", {"data": lab}) for k, lab in enumerate("ab")]
        d = draft([_write(rec, msgs)])
        sensors = {s["name"]: (s["field"], s["names"]) for s in d.data["sensors"]}
        want = {"joint": ("position", ["Arm"])}
        if with_v:
            want |= {"wheel": ("velocity", ["Roller"]), "velocity": ("velocity", ["Arm"])}
        assert sensors == want
        what = next(c.what for c in d.topics if c.topic == "/joint_states")
        instead = "their velocities instead" if with_v else "no velocities to read instead"
        assert f"position of Roller (wheels turn without bound: {instead})" in what
        assert "its angle spans more than a turn" in what or not with_v


def test_every_numeric_type_through_fields_and_what_is_never_a_sensor(tmp_path: Path) -> None:
    """Odometry (its twist), TwistStamped, Float64MultiArray and two IMUs are drafted; a command,
    the clock and the transform tree are not, each with its reason."""
    rng = np.random.default_rng(0)
    msgs: list[tuple[int, str, str, dict]] = [
        (T0 + k * 5 * 10**9, "/activity/commanded", "std_msgs/msg/String", {"data": lab}) for k, lab in enumerate("ab")
    ]
    for t in np.arange(0, 10, 0.05):
        ns, v = T0 + int(t * 1e9), rng.normal(size=3)
        msgs += [
            (ns, "/odom", "nav_msgs/msg/Odometry", {"pose": {"pose": {"position": {"x": t, "y": 0.1 * t}}},
                                                   "twist": {"twist": {"linear": {"x": v[0]}, "angular": {"z": v[1]}}}}),
            (ns, "/cmd_vel", "geometry_msgs/msg/Twist", {"linear": {"x": 1.0 if t < 5 else 0.0}}),
            (ns, "/base/twist", "geometry_msgs/msg/TwistStamped", {"twist": {"linear": {"x": v[2]}}}),
            (ns, "/motors/currents", "std_msgs/msg/Float64MultiArray", {"data": rng.normal(size=4)}),
            (ns, "/clock", "rosgraph_msgs/msg/Clock", {"clock": {"sec": int(t), "nanosec": 0}}),
            (ns, "/tf", "tf2_msgs/msg/TFMessage", {"transforms": [{"transform": {"translation": {"x": t}}}]}),
        ]
        for where in ("base", "torso"):
            msgs.append((ns, f"/imu/{where}", "sensor_msgs/msg/Imu", {
                "angular_velocity": dict(zip("xyz", rng.normal(size=3))), "linear_acceleration": dict(zip("xyz", rng.normal(size=3))),
                "orientation_covariance": [-1.0] + [0.0] * 8}))
    d = draft([_write(tmp_path / "base.mcap", msgs)])
    sensors = {s["name"]: s for s in d.data["sensors"]}
    assert list(sensors) == ["base_imu", "torso_imu", "twist", "array", "odometry"]  # IMUs, then the rest by topic
    assert sensors["odometry"]["paths"] == ["twist.twist.linear.x", "twist.twist.angular.z"]
    assert sensors["array"]["paths"] == ["data[0]", "data[1]", "data[2]", "data[3]"]
    assert sensors["array"]["names"] == ["MotorsCurrents0", "MotorsCurrents1", "MotorsCurrents2", "MotorsCurrents3"]
    assert sensors["twist"]["paths"] == ["twist.linear.x"]
    what = {c.topic: c.what for c in d.topics}
    assert "pose (the base's place in the world: unbounded, as a wheel angle)" in what["/odom"]
    assert "twist.covariance (a covariance: the driver's constants, no reading)" in what["/odom"]
    assert what["/cmd_vel"].startswith("skipped: a command (what was asked, not what the body did)")
    assert what["/clock"] == "skipped: the clock, no reading"
    assert what["/tf"].startswith("skipped: the transform tree")
    assert {c.topic for c in d.topics} == {"/activity/commanded", "/odom", "/cmd_vel", "/base/twist", "/motors/currents",
                                           "/clock", "/tf", "/imu/base", "/imu/torso"}
    prof = load_profile(_profile_file(tmp_path, d.text))
    assert prof.rate_hz == 10 and len(prof.attributes) == 2 * 9 + 4 + 1 + 2  # IMU: rate, gravity, motion


def _profile_file(tmp: Path, text: str) -> Path:
    (tmp / "p.toml").write_text(text)
    return tmp / "p.toml"


def test_grid_rule() -> None:
    assert [_nice_floor(x) for x in (7.15, 1.078, 0.55, 110.0, 2.0)] == [5.0, 1.0, 0.5, 100.0, 2.0]
    assert grid_rate({"a": 6.5, "b": 100.0})[0] == 5
    assert grid_rate({"a": 0.98})[0] == 1  # jitter: ~1 Hz data, 1 Hz grid
    assert grid_rate({"a": 0.85})[0] == 0.5  # never faster than a sensor (beyond jitter) ...
    assert grid_rate({"a": 200.0, "b": 30.0})[0] == 10  # ... and never beyond the method's 10 Hz


def test_a_given_rate_faster_than_a_sensor_is_said(arm: list[Path], tmp_path: Path) -> None:
    _, doc = _init(*map(str, arm), "--rate", "10", "-o", str(tmp_path / "p.toml"))
    assert doc["rate_hz"] == 10 and doc["rate_rule"] == "rate_hz = 10: as given"
    assert any(n.startswith("rate_hz = 10 is faster than sensor 'velocity' reads (") for n in doc["notes"])


# ---------------------------------------------------------------- the real bags of ../shared


def _fields(msg: Any) -> Any:
    """A decoded message without the type's constants (rosbags lists them among the fields)."""
    if isinstance(msg, dict):
        return {k: _fields(v) for k, v in msg.items() if not k.isupper()}
    return msg


def _annotated_copy(src_path: Path, dst: Path, labels: tuple[str, ...]) -> Path:
    """The real recording's messages, decoded by the library and written again with the project's
    writer, plus labels splitting it in equal parts (the real bags carry no annotation)."""
    src = open_source(src_path)
    try:
        msgs = []
        for batch in src.batches(None):
            dec = src.decoder(batch.channel)
            msgs += [(int(batch.log_ns[i]), batch.channel.topic, batch.channel.type, _fields(to_builtin(dec(batch.data(i)))))
                     for i in range(len(batch))]
    finally:
        src.close()
    t0, t1 = min(m[0] for m in msgs), max(m[0] for m in msgs)
    msgs += [(t0 + (t1 - t0) * k // len(labels), "/activity/commanded", "std_msgs/msg/String", {"data": lab})
             for k, lab in enumerate(labels)]
    return _write(dst, msgs)


def test_real_bags_without_labels_fail_clearly_and_say_what_they_hold(shared: Path, tmp_path: Path) -> None:
    real = shared / "realbags"
    r2 = real / "rosbag2" / "rosbag2_py" / "test" / "resources" / "mcap"
    for rec in (real / "plotjuggler" / "fake_joint_state.bag", real / "plotjuggler" / "rosbag2_test", r2 / "talker"):
        res = runner.invoke(app, ["profile", "init", str(rec), "-o", str(tmp_path / "never.toml")])
        assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1, res.output
        assert "--annotation" in res.output and "/activity/commanded" in res.output
    assert not (tmp_path / "never.toml").exists()
    joints = {c.topic: c for c in survey([real / "plotjuggler" / "fake_joint_state.bag"])}
    assert joints["/fake_joints_state"].sensors == ("joint",)  # its velocities and efforts are all zero
    assert "velocity of every joint (constant over all recordings)" in joints["/fake_joints_state"].what
    bag2 = {c.topic: c for c in survey([real / "plotjuggler" / "rosbag2_test"])}
    assert bag2["/imu"].sensors == ("imu",) and bag2["/pose"].sensors == ("pose",)
    assert bag2["/rosout"].what == "skipped: no messages in rosbag2_test"
    talker = {c.topic: c.what for c in survey([r2 / "talker"])}
    assert talker["/rosout"] == "skipped: log messages, no reading"
    wrong = real / "rosbag2" / "rosbag2_tests" / "resources" / "mcap" / "wrong_rmw_test"
    assert {c.what for c in survey([wrong])} == {"skipped: message encoding 'wrong_format', which proprio-logs cannot decode"}


@pytest.mark.slow
def test_real_imu_bag_annotated_trains_unedited(shared: Path, tmp_path: Path) -> None:
    rec = _annotated_copy(shared / "realbags" / "plotjuggler" / "rosbag2_test", tmp_path / "imu.mcap", ("still", "moved"))
    toml = tmp_path / "imu.toml"
    _, doc = _init(str(rec), "-o", str(toml))
    prof = load_profile(toml)
    assert prof.classes == ("still", "moved") and prof.rate_hz == 10  # 25 Hz streams: the method's 10 Hz
    assert {s.name for s in prof.sensors} == {"imu", "battery", "pose"}
    _train(tmp_path, toml, [rec])
