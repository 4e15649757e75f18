"""The physical check without one-simulator constants: thresholds from each recording's noise
floor, a velocity-level comparison for slow pulls, side motion for pushes, and the two scenarios."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.analyze.physical import VELOCITY_SIGMAS, _velocity_slip, noise_floor

ROOT = Path(__file__).resolve().parents[2]


def test_noise_floor_is_robust_and_from_quiet_rows() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 0.05, (2000, 2))
    x[:100] += 5.0  # a jolt does not raise the floor
    quiet = np.ones(2000, dtype=bool)
    assert noise_floor(x, quiet) == pytest.approx(0.05, rel=0.15)
    loud = x * np.where(np.arange(2000) < 1000, 1.0, 10.0)[:, None]
    assert noise_floor(loud, np.arange(2000) >= 1000) == pytest.approx(0.5, rel=0.15)
    assert noise_floor(x, np.zeros(2000, dtype=bool)) == pytest.approx(0.05, rel=0.2)  # too few quiet rows: all
    assert noise_floor(np.zeros((50, 2)), np.ones(50, dtype=bool), floor=0.01) == 0.01


@pytest.mark.parametrize("noise, found", [(0.04, True), (0.4, False)])
def test_velocity_level_threshold_follows_the_noise_floor(noise: float, found: bool) -> None:
    """A pull that slows the base by 0.6 m/s over 1.5 s, its wheels turning on: found in an
    ordinary IMU's noise, not in ten times that (the threshold is the recording's own)."""
    rng = np.random.default_rng(1)
    tt = np.arange(0.0, 60.0, 0.1)
    lin = rng.normal(0.0, noise, (len(tt), 2))
    pull = (tt >= 30.0) & (tt < 31.5)
    lin[pull, 0] -= 0.4
    hit = _velocity_slip(lin, np.zeros((len(tt), 2)), tt, np.ones(len(tt), dtype=bool), 10)
    assert hit[(tt >= 30.5) & (tt < 31.5)].any() == found
    assert not hit[tt < 29.0].any()
    assert VELOCITY_SIGMAS > 10


def test_scenarios_plan() -> None:
    from proprio_logs.sim.simulate import plan_scenario

    _, slick = plan_scenario("pepper", "slick-interference", 3)
    assert slick.drag is not None and 1.0 <= slick.drag.ramp_s <= 2.0 and slick.drag.velocity < 0
    _, push = plan_scenario("pepper", "push", 3)
    assert push.drag is not None and not push.drag.along and abs(push.drag.lateral) > 0.3
    _, old = plan_scenario("pepper", "interference", 3)
    assert old.drag.ramp_s == 0.3 and old.drag.along and old.drag.lateral == 0.0
    from proprio_logs.sim.scenarios import ScenarioError

    with pytest.raises(ScenarioError, match="wheeled base"):
        plan_scenario("nao", "push", 1)


@pytest.fixture(scope="module")
def scored(tmp_path_factory):
    pytest.importorskip("mujoco")
    sys.path.insert(0, str(ROOT / "tools"))
    from score_diff_control import score_event, score_one

    from proprio_logs.sim.params import Realism
    from proprio_logs.sim.simulate import simulate

    d = tmp_path_factory.mktemp("floor")
    out = {}
    for name, scenario, seed, realism in (
        ("slick", "slick-interference", 7012, Realism()),
        ("slick-rnd", "slick-interference", 7013, Realism(randomise=True, unit=7013 % 7 + 1)),
        ("push", "push", 7016, Realism()),
        # a pull whose wheels stop under it bent the wheel map's first fit (refitted without the slip)
        ("slick-bent-fit", "slick-interference", 7225, Realism()),
        # a noisy IMU: the pull reaches 13 noise floors, found because the wheels' currents rise
        ("slick-noisy-imu", "slick-interference", 7221, Realism(randomise=True, unit=7221 % 7 + 1)),
        ("clean-rnd", "script", 7301, Realism(randomise=True, unit=5)),
    ):
        floor = "slick" if scenario == "slick-interference" else "grip"
        p = Path(simulate("pepper", scenario, seed, d / f"{name}.mcap", floor=floor,
                          duration_s=60.0 if scenario == "script" else None, realism=realism).path)
        out[name] = score_one(p, None, 0.5) if scenario == "script" else score_event(p, scenario, floor, seed, realism, None, 0.5)
    return out


@pytest.mark.parametrize("name", ["slick", "slick-rnd", "push", "slick-bent-fit", "slick-noisy-imu"])
def test_drags_and_pushes_found_within_half_a_second_of_the_force(scored, name: str) -> None:
    """Dated from the force's start (the wheels' load), not from when the body turns round:
    a pull that builds up over 1-2 s on a slick floor reverses the body ~1 s after it starts."""
    r = scored[name]
    assert r["physical_checked"] and r["injected"]["found"]
    assert -0.25 <= r["injected"]["delay_s"] <= 0.5
    assert all(ev["found"] and ev["kind"] == "interference" for ev in r["events"])
    assert r["false_alarms"] == 0


def test_clean_randomised_recording_has_no_deviation(scored) -> None:
    r = scored["clean-rnd"]
    assert r["physical_checked"] and r["deviations"] == []
