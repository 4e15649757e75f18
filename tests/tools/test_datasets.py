"""tools/datasets/*: each converter on a few rows in its data set's own format, written here, run as
its CLI; the MCAPs read back with open_recording carry the rows, the real clocks and the labels."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from proprio_logs import open_recording
from proprio_logs.profiles import parse_profile

TOOLS = Path(__file__).resolve().parents[2] / "tools" / "datasets"
T0 = 1_600_000_000_000_000_000
LABEL = {"topic": "/activity/commanded", "field": "data"}
IMU = {
    "name": "imu",
    "kind": "imu",
    "topic": "/imu/data",
    "outputs": [{"field": "angular_velocity", "name": "Gyro"}, {"field": "linear_acceleration", "name": "Acc"}],
}


def convert(name: str, source: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(TOOLS / f"{name}.py"), str(source), str(out), *extra],
        capture_output=True,
        text=True,
        timeout=300,
    )


def ok(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode == 0, proc.stderr


def profile(classes: list[str], *sensors: dict) -> object:
    return parse_profile(
        {"name": "t", "rate_hz": 10, "classes": classes, "annotation": LABEL, "sensors": list(sensors)}
    )


def joint(name: str, topic: str, field: str, names: list[str]) -> dict:
    n = len(names)
    return {
        "name": name,
        "kind": "joint_state",
        "topic": topic,
        "field": field,
        "prefix": f"{name}_",
        "names": names,
        "lo": [-100.0] * n,
        "hi": [100.0] * n,
    }


def write_csv(path: Path, header: str, rows: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows) + "\n")


def imu_rows(n: int, rate: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([np.arange(n) / rate, rng.normal(size=(n, 6))])


def test_borealtc_runs_wheels_imu_and_labels(tmp_path: Path) -> None:
    src, out = tmp_path / "borealtc", tmp_path / "mcap"
    imu, pro = imu_rows(20, 100.0, 0), np.column_stack([np.arange(3) / 6.5, [[1.0, 2.0, 0.1, 0.2]] * 3])
    for terrain in ("ASPHALT", "SNOW"):
        write_csv(src / terrain / "imu_00.csv", "time,wx,wy,wz,ax,ay,az", imu)
        write_csv(src / terrain / "pro_00.csv", "time,curL,curR,velL,velR", pro)
    write_csv(src / "SNOW" / "imu_01.csv", "time,wx,wy,wz,ax,ay,az", imu)  # its pro file is missing
    (src / "MIXED").mkdir()
    (src / "MIXED" / "pro_00.csv").write_text(
        "time,curL,curR,velL,velR,terrain\n0.0,1,1,0,0,\n0.5,1,1,0,0,FLOORING\n1.0,1,1,0,0,FLOORING\n1.5,1,1,0,0,\n"
    )
    ok(convert("borealtc", src, out))
    splits = json.loads((out / "splits.json").read_text())
    assert sorted(splits["train"] + splits["test"]) == ["asphalt_00.mcap", "snow_00.mcap"]
    assert splits["skipped"] == ["snow_01"] and splits["extra"] == ["mixed_00.mcap"]
    assert sorted(r for f in splits["folds"] for r in f) == splits["train"]  # folds of the training runs only
    prof = profile(
        ["asphalt", "snow"],
        IMU,
        joint("vel", "/wheels/joint_states", "velocity", ["left_wheel", "right_wheel"]),
        joint("cur", "/wheels/joint_states", "effort", ["left_wheel", "right_wheel"]),
    )
    rec = open_recording(out / "snow_00.mcap", prof)
    np.testing.assert_allclose(rec.streams["imu"].values, imu[:, 1:])
    assert rec.streams["imu"].t_ns[1] - rec.streams["imu"].t_ns[0] == 10_000_000
    np.testing.assert_allclose(rec.streams["vel"].values, pro[:, 3:5])
    np.testing.assert_allclose(rec.streams["cur"].values, pro[:, 1:3])
    assert rec.annotations.labels == ("snow",) and rec.annotations.t_ns.tolist() == [T0]
    mixed = open_recording(
        out / "mixed_00.mcap",
        parse_profile(
            {
                "name": "m",
                "rate_hz": 10,
                "classes": ["flooring", "snow"],
                "annotation": LABEL,
                "sensors": [joint("cur", "/wheels/joint_states", "effort", ["left_wheel", "right_wheel"])],
            }
        ),
    )
    assert mixed.annotations.labels == ("unlabelled", "flooring", "unlabelled")
    assert mixed.annotations.t_ns.tolist() == [T0, T0 + 500_000_000, T0 + 1_500_000_000]
    again = convert("borealtc", src, out)  # our own outputs are replaced only with --force
    assert again.returncode == 2 and again.stderr.count("\n") == 1 and "--force" in again.stderr
    ok(convert("borealtc", src, out, "--force"))


def test_vulpi_reads_its_own_column_order(tmp_path: Path) -> None:
    src, out = tmp_path / "vulpi", tmp_path / "mcap"
    for k in (1, 2):
        write_csv(src / "CONCRETE" / f"imu_{k}.csv", "time,wx,wy,wz,ax,ay,az", imu_rows(10, 50.0, k))
        write_csv(
            src / "CONCRETE" / f"pro_{k}.csv",
            "time,velL,velR,curL,curR",
            np.column_stack([np.arange(3) / 15.0, [[0.5, 0.6, 3.0, 4.0]] * 3]),
        )
    ok(convert("vulpi", src, out))
    splits = json.loads((out / "splits.json").read_text())
    assert len(splits["test"]) == 1 and len(splits["train"]) == 1  # whole runs, one of the two held out
    rec = open_recording(
        out / "concrete_1.mcap",
        profile(
            ["concrete", "ploughed"],
            joint("vel", "/wheels/joint_states", "velocity", ["left_wheel", "right_wheel"]),
            joint("cur", "/wheels/joint_states", "effort", ["left_wheel", "right_wheel"]),
        ),
    )
    np.testing.assert_allclose(rec.streams["vel"].values[0], [0.5, 0.6])
    np.testing.assert_allclose(rec.streams["cur"].values[0], [3.0, 4.0])


def test_ur3_cobotops_cycles_flags_and_real_clock(tmp_path: Path) -> None:
    src, out = tmp_path / "ur3", tmp_path / "mcap"
    src.mkdir()
    header = (
        "Num;Timestamp;Current_J0;Temperature_T0;Current_J1;Temperature_J1;Current_J2;Temperature_J2;"
        "Current_J3;Temperature_J3;Current_J4;Temperature_J4;Current_J5;Temperature_J5;Speed_J0;Speed_J1;"
        "Speed_J2;Speed_J3;Speed_J4;Speed_J5;Tool_current;cycle ;Robot_ProtectiveStop;grip_lost;;;"
    )

    def row(k: int, sec: int, cycle: int, stop: str, lost: str, blank: bool = False) -> str:
        cur = [f"{k},{j}" for j in range(6)]  # decimal commas: current of joint j is k + j/10
        temps = [f"3{j},5" for j in range(6)]
        speeds = [f"-0,{j}{k}" for j in range(6)]
        values = [v for pair in zip(cur, temps) for v in pair] + speeds + ["0,25"]
        if blank:
            values = [""] * len(values)
        return ";".join([str(k), f"2022-10-26T08:17:{sec:02d}.500Z", *values, str(cycle), stop, lost, "", ""])

    lines = [
        header,
        row(1, 0, 1, "False", "False"),
        row(2, 1, 1, "True", "False"),
        row(3, 2, 1, "False", "False", blank=True),
        row(4, 3, 1, "False", "False"),
        row(5, 4, 2, "False", "True"),
        row(6, 5, 2, "True", "True"),
        row(7, 6, 2, "False", "False"),
    ]
    (src / "dataset_02052023.csv").write_text("\n".join(lines) + "\n")
    ok(convert("ur3_cobotops", src, out))
    splits = json.loads((out / "splits.json").read_text())
    assert splits["train"] == ["run_000_cycle_001.mcap"] and splits["test"] == ["run_001_cycle_002.mcap"]
    assert sorted(r for f in splits["folds"] for r in f) == splits["train"]
    names = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]
    temps = {
        "name": "temp",
        "kind": "fields",
        "topic": "/joint_temperatures",
        "paths": [f"data[{j}]" for j in range(6)],
        "lo": [0.0] * 6,
        "hi": [100.0] * 6,
    }
    prof = profile(
        ["normal", "protective_stop", "grip_lost"],
        joint("cur", "/joint_states", "effort", names),
        joint("spd", "/joint_states", "velocity", names),
        temps,
    )
    first = open_recording(out / "run_000_cycle_001.mcap", prof)
    np.testing.assert_allclose(first.streams["cur"].values[:, 2], [1.2, 2.2, 4.2])  # the blank row left out
    np.testing.assert_allclose(first.streams["spd"].values[0], [-0.01, -0.11, -0.21, -0.31, -0.41, -0.51])
    np.testing.assert_allclose(first.streams["temp"].values[0], [30.5, 31.5, 32.5, 33.5, 34.5, 35.5])
    start = 1_666_772_220_500_000_000  # 2022-10-26T08:17:00.5Z
    assert first.streams["cur"].t_ns.tolist() == [start, start + 10**9, start + 3 * 10**9]
    assert first.annotations.labels == ("normal", "protective_stop", "normal")
    second = open_recording(out / "run_001_cycle_002.mcap", prof)
    assert second.annotations.labels == ("grip_lost", "protective_stop", "normal")  # both flags: the stop


def test_hiro_snap_wrench_joints_and_phases(tmp_path: Path) -> None:
    src, out = tmp_path / "hiro", tmp_path / "mcap"
    t = np.arange(12) * 0.005
    wrench = np.column_stack([t, np.arange(12 * 6).reshape(12, 6) / 10.0])
    angles = np.column_stack([t, np.tile(np.linspace(-1, 1, 6), (12, 1))])
    for trial, states in (
        ("20121127-HIROSA-S-02", "0.0\n0.02\n0.03\n0.045\n"),
        ("20121127-HIROSA-S-30", "0.0\n0.01"),
        ("20160930-HIRO_ERROR-05", ""),
    ):
        d = src / trial
        d.mkdir(parents=True)
        (d / "R_Torques.dat").write_text("".join("\t".join(f"{x:g}" for x in r) + "\t\n" for r in wrench))
        text = "".join(" ".join(f"{x:g}" for x in r) + "\n" for r in angles)
        (d / "R_Angles.dat").write_text(text + "0.06 0.1 0.2")  # a cut last line, as in S-02
        (d / "R_State.dat").write_text(states)
    ok(convert("hiro_snap", src, out))
    splits = json.loads((out / "splits.json").read_text())
    assert splits["skipped"] == ["20160930-HIRO_ERROR-05"]
    assert sorted(splits["train"] + splits["test"]) == ["20121127-HIROSA-S-02.mcap", "20121127-HIROSA-S-30.mcap"]
    assert sorted(r for f in splits["folds"] for r in f) == splits["train"]
    ft = {
        "name": "ft",
        "kind": "fields",
        "topic": "/wrist/wrench",
        "paths": [f"wrench.{a}.{c}" for a in ("force", "torque") for c in "xyz"],
        "lo": [-99.0] * 6,
        "hi": [99.0] * 6,
    }
    prof = profile(
        ["approach", "rotation", "insertion", "mating"],
        ft,
        joint("q", "/joint_states", "position", [f"RARM_JOINT{k}" for k in range(6)]),
    )
    rec = open_recording(out / "20121127-HIROSA-S-02.mcap", prof)
    np.testing.assert_allclose(rec.streams["ft"].values, wrench[:, 1:])
    assert np.diff(rec.streams["ft"].t_ns).tolist() == [5_000_000] * 11
    np.testing.assert_allclose(rec.streams["q"].values, angles[:, 1:])  # 12 rows: the cut line dropped
    assert rec.annotations.labels == ("approach", "rotation", "insertion", "mating")
    assert rec.annotations.t_ns.tolist() == [T0, T0 + 20_000_000, T0 + 30_000_000, T0 + 45_000_000]
    assert open_recording(out / "20121127-HIROSA-S-30.mcap", prof).annotations.labels == ("approach", "rotation")


@pytest.mark.parametrize("bad", ["missing", "empty"])
def test_bad_source_is_one_line_exit_2(tmp_path: Path, bad: str) -> None:
    src = tmp_path / "src"
    if bad == "empty":
        src.mkdir()
    proc = convert("hiro_snap", src, tmp_path / "out")
    assert proc.returncode == 2 and proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1


def test_hapt_experiments_labels_and_person_split(tmp_path: Path) -> None:
    src, out = tmp_path / "RawData", tmp_path / "mcap"
    src.mkdir()
    rng = np.random.default_rng(3)
    acc = {stem: rng.normal(size=(30, 3)) for stem in ("exp01_user01", "exp03_user02")}
    for stem, a in acc.items():
        np.savetxt(src / f"acc_{stem}.txt", a)
        np.savetxt(src / f"gyro_{stem}.txt", a[:, ::-1])
    (src / "labels.txt").write_text("1 1 5 6 15\n1 1 7 16 20\n3 2 1 1 30\n")
    ok(convert("hapt", src, out))
    splits = json.loads((out / "splits.json").read_text())
    assert splits["train"] == ["exp01_user01.mcap"] and splits["test"] == ["exp03_user02.mcap"]  # volunteer 2 tests
    prof = profile(["standing", "stand_to_sit", "walking"], IMU)
    rec = open_recording(out / "exp01_user01.mcap", prof)
    np.testing.assert_allclose(rec.streams["imu"].values[:, 3:], acc["exp01_user01"] * 9.80665)
    np.testing.assert_allclose(rec.streams["imu"].values[:, :3], acc["exp01_user01"][:, ::-1])
    assert np.diff(rec.streams["imu"].t_ns).tolist() == [20_000_000] * 29
    # samples 6..15 standing, 16..20 stand_to_sit (numbered from 1), the rest unlabelled
    assert rec.annotations.labels == ("unlabelled", "standing", "stand_to_sit", "unlabelled")
    assert rec.annotations.t_ns.tolist() == [T0 + k * 20_000_000 for k in (0, 5, 15, 20)]
