"""The MJCF models and the scenario plans (fast: no simulation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from proprio_logs.profiles import load_profile  # noqa: E402
from proprio_logs.sim import SCENARIOS, ScenarioError, simulate  # noqa: E402
from proprio_logs.sim.nao_model import nao_mjcf  # noqa: E402
from proprio_logs.sim.params import PepperParams, Realism, unit_biases  # noqa: E402
from proprio_logs.sim.pepper_model import WHEELS, pepper_mjcf  # noqa: E402
from proprio_logs.sim.scenarios import command_profile  # noqa: E402
from proprio_logs.sim.simulate import plan_scenario  # noqa: E402


def _joints(m: object) -> set[str]:
    return {m.joint(i).name for i in range(m.njnt)}  # type: ignore[attr-defined]


def test_pepper_model_has_profile_joints_wheels_and_mass() -> None:
    m = mujoco.MjModel.from_xml_string(pepper_mjcf(PepperParams()))
    names = set(load_profile("pepper").sensor("joint").names)
    assert names | set(WHEELS) <= _joints(m)
    assert {m.actuator(i).name for i in range(m.nu)} == names | set(WHEELS)
    assert 26 < float(m.body_subtreemass[0]) < 30
    # The base moves through physics: planar slide/slide/hinge joints, not a mocap body.
    assert {"base_x", "base_y", "base_yaw", "base_pitch", "base_roll"} <= _joints(m)
    assert m.nmocap == 0
    # Profile limits are the model's joint ranges.
    s = load_profile("pepper").sensor("joint")
    j = m.joint("LElbowRoll")
    assert np.allclose(m.jnt_range[j.id], [s.lo[s.names.index("LElbowRoll")], s.hi[s.names.index("LElbowRoll")]])


def test_nao_model_has_the_25_profile_joints() -> None:
    m = mujoco.MjModel.from_xml_string(nao_mjcf())
    names = set(load_profile("nao").sensor("joint").names)
    assert len(names) == 25 and names <= _joints(m)
    assert 5.0 < float(m.body_subtreemass[0]) < 5.7


@pytest.mark.parametrize("robot,reps,extent", [("pepper", 5, 2.0), ("nao", 2, 1.0)])
def test_script_plan_is_the_reference_sequence(robot: str, reps: int, extent: float) -> None:
    _, plan = plan_scenario(robot, "script", 0)
    moves = [c for c in plan.commands if c.activity != "standing"]
    seq = ["rotate_cw", "forward", "right", "rotate_ccw", "backward", "left"]
    assert [c.activity for c in moves] == seq * reps
    assert all(c.extent == pytest.approx(extent) for c in moves if not c.activity.startswith("rotate"))
    assert all(c.extent == pytest.approx(2 * math.pi) for c in moves if c.activity.startswith("rotate"))
    lo, hi = Realism().latency_s if robot == "pepper" else Realism().gait_latency_s
    assert all(lo <= c.latency_s <= hi for c in moves)
    assert robot == "pepper" or min(c.latency_s for c in moves) > 0.2  # a biped starts later
    stands = [c for c in plan.commands if c.activity == "standing"]
    assert all(c.duration_s == pytest.approx(2.5) for c in stands)
    # "standing" is annotated as the blocking move returns: within the settle time of its end.
    cmds = list(plan.commands)
    for c, after in zip(cmds, cmds[1:], strict=False):
        if c.activity != "standing":
            assert after.activity == "standing"
            assert 0.0 <= after.t_s - (c.t_s + c.latency_s + c.duration_s) <= Realism().settle_s[1] + 1e-9
    classes = set(load_profile(robot).classes)
    assert {c.activity for c in plan.commands} <= classes
    if robot == "pepper":
        assert 300 < plan.end_s < 360  # "a little over 5 minutes"


def test_seeds_vary_speed_and_floor_but_are_deterministic() -> None:
    a, plan_a = plan_scenario("pepper", "script", 1)
    b, plan_b = plan_scenario("pepper", "script", 1)
    c, _ = plan_scenario("pepper", "script", 2)
    assert a == b and plan_a == plan_b
    assert a.speed != c.speed and a.floor_mu != c.floor_mu and a.posture != c.posture
    assert abs(a.speed / 0.35 - 1) <= 0.1
    slick, _ = plan_scenario("pepper", "script", 1, floor="slick")
    assert slick.floor_mu < 0.2 < a.floor_mu


def test_recordings_of_one_unit_share_its_sensor_biases() -> None:
    """The method recorded all ten sessions on one robot: its IMU biases, current offsets and
    load distribution are the unit's, drifting a little per session; another unit differs."""
    rngs = [np.random.default_rng(s) for s in range(3)]
    same = [unit_biases("pepper", 20, Realism(), r) for r in rngs[:2]]
    other = unit_biases("pepper", 20, Realism(unit=1), rngs[2])
    for field in ("gyro", "acc", "current"):
        a, b = (getattr(u, field) for u in same)
        spread_within = np.abs(a - b).mean()
        assert spread_within > 0  # the session drift exists
        assert np.abs(a - getattr(other, field)).mean() > 2 * spread_within
    assert unit_biases("nao", 25, Realism(), np.random.default_rng(0)).current.shape == (25,)
    pa, _ = plan_scenario("pepper", "script", 1)
    pb, _ = plan_scenario("pepper", "script", 2)
    pc, _ = plan_scenario("pepper", "script", 1, realism=Realism(unit=3))
    d_same = np.hypot(*np.subtract(pa.com_shift, pb.com_shift))
    assert d_same < np.hypot(*np.subtract(pa.com_shift, pc.com_shift))


def test_skipped_command_is_annotated_but_not_driven() -> None:
    _, plan = plan_scenario("pepper", "skipped-command", 3)
    skipped = [c for c in plan.commands if not c.executed]
    assert 1 <= len(skipped) <= 2
    c = skipped[0]
    t = np.linspace(c.t_s, c.t_s + c.latency_s + c.duration_s, 50)
    p, _ = plan_scenario("pepper", "skipped-command", 3)
    assert np.all(command_profile(plan, t, speed=p.speed, yaw_rate=p.yaw_rate, accel=p.accel, yaw_accel=p.yaw_accel) == 0)


def test_interference_plan_drags_half_way_through_the_move() -> None:
    _, plan = plan_scenario("pepper", "interference", 0)
    assert [c.activity for c in plan.commands] == ["standing", "forward", "standing"]
    fwd = plan.commands[1]
    assert plan.drag is not None
    assert fwd.t_s + 0.3 * fwd.duration_s < plan.drag.t_s < fwd.t_s + 0.7 * fwd.duration_s


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"robot": "pepper", "scenario": "dance"}, "Unknown scenario 'dance'; expected one of " + ", ".join(SCENARIOS) + "."),
        ({"robot": "r2d2", "scenario": "script"}, "Unknown robot 'r2d2'; expected one of pepper, nao."),
        ({"robot": "pepper", "scenario": "script", "floor": "ice"}, "Unknown floor 'ice'; expected one of grip, slick."),
        (
            {"robot": "nao", "scenario": "interference"},
            "Scenario 'interference' needs the wheeled base's physics; it exists for robot 'pepper' only.",
        ),
    ],
)
def test_bad_arguments_raise_scenario_error(tmp_path: object, kwargs: dict, message: str) -> None:
    with pytest.raises(ScenarioError) as e:
        simulate(seed=0, out=tmp_path / "x.mcap", **kwargs)  # type: ignore[operator]
    assert str(e.value) == message
