"""The arms' physical check (`analyze.physical.joints`) on simulated Pepper and Nao recordings.

Real recordings of the simulator (`proprio_logs.sim`), read by the real reader with the joint
command beside the profile's sensors; the shipped arm models (`models/<robot>-arms.onnx`, fitted
on seeds 9361-9364 and calibrated on 9461-9466) where a test needs a calibrated threshold.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from proprio_logs.analyze.kinds import ARM_BLOCKED, ARM_PAYLOAD, ARM_PUSHED, kind_of  # noqa: E402
from proprio_logs.analyze.physical.joint_model import (  # noqa: E402
    arm_joints,
    arm_of,
    default_joint_path,
    fit_joint_model,
    joint_command_sensors,
    joint_signals,
    load_joint_model,
)
from proprio_logs.analyze.physical.joints import fit_noise, joint_check, joint_residuals  # noqa: E402
from proprio_logs.ingest import open_recording  # noqa: E402
from proprio_logs.profiles import load_profile  # noqa: E402
from proprio_logs.sim import simulate  # noqa: E402
from proprio_logs.sim.simulate import T0_NS, plan_scenario  # noqa: E402

EXPECTED = {"arm-push": ARM_PUSHED, "arm-block": ARM_BLOCKED, "arm-payload": ARM_PAYLOAD}


def _signals(path: Path, robot: str):
    prof = load_profile(robot)
    return joint_signals(open_recording(path, prof, extra_sensors=joint_command_sensors(prof)), prof)


def test_arm_joints_and_kinds_are_registered() -> None:
    assert arm_joints(load_profile("pepper")) == tuple(
        f"{s}{j}" for s in "LR" for j in ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll", "WristYaw")
    )
    assert arm_of("LElbowRoll") == "L" and arm_of("elbow_joint") == "arm"
    for k in (ARM_PUSHED, ARM_BLOCKED, ARM_PAYLOAD):
        assert kind_of(k).name == k and kind_of(k).rgba


def test_fitted_model_predicts_clean_currents_and_survives_onnx(tmp_path) -> None:
    """Fitted on one clean recording of 100 s, the model explains most of another's shoulder
    currents (gravity's joints; the others barely load in 100 s) and joint positions, and its
    ONNX file predicts what the weights do."""
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    simulate("pepper", "arm-motions", 7331, a, duration_s=100.0)
    simulate("pepper", "arm-motions", 7332, b, duration_s=100.0)
    fit, other = _signals(a, "pepper"), _signals(b, "pepper")
    assert fit.target is not None
    model = fit_noise(fit_joint_model([fit], load_profile("pepper")), [fit])
    cur, pos = model.predict(other)
    ok = other.valid
    explained = []
    for y, x in ((other.current, cur), (other.position, pos)):
        res = (y - x)[ok] - np.median((y - x)[ok], axis=0)
        explained.append(1 - res.var(0) / y[ok].var(0))
    shoulders = [other.names.index(f"{s}ShoulderPitch") for s in "LR"]  # gravity's joints
    assert (explained[0][shoulders] > 0.8).all(), explained[0]
    assert np.median(explained[1]) > 0.95, explained[1]
    loaded = load_joint_model(model.with_thresholds({"current": 9.0, "position": 9.0}, {}).save(tmp_path / "m.onnx"))
    cur2, pos2 = loaded.predict(other)
    assert np.allclose(cur2, cur, atol=1e-3 * np.abs(cur).max()) and np.allclose(pos2, pos, atol=1e-3)
    r = joint_residuals(loaded, other)
    assert r.channels[0] == "current.LShoulderPitch" and r.z.shape == (len(other.t_ns), 20)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["arm-push", "arm-block", "arm-payload"])
def test_shipped_pepper_model_finds_the_loads(tmp_path, scenario: str) -> None:
    """Every push and block of a development seed's recording is reported (payloads: 2 of 3;
    the dev seeds found 15 of 18), on its arm, within 0.3 s of its start, and nothing else is.
    Kind: at least 2 of the 3 (pushes and payloads differ only by the force's direction,
    `joints.lift_cosine`)."""
    path = default_joint_path("pepper")
    if path is None:
        pytest.skip("no shipped pepper arm model (tools/train_body_model.py --arms pepper)")
    model = load_joint_model(path)
    seed = 7405
    rec = tmp_path / f"{scenario}.mcap"
    simulate("pepper", scenario, seed, rec)
    devs = joint_check(model, _signals(rec, "pepper"))
    _, plan = plan_scenario("pepper", scenario, seed)
    t0 = T0_NS + seed * 3_600_000_000_000
    found = right = 0
    for e in plan.arm_events:
        s = t0 + int(e.t_s * 1e9)
        match = [d for d in devs if abs(d.start_ns - s) <= 300_000_000]
        if match:
            found += 1
            assert match[0].observed == e.arm, (e, devs)
            right += match[0].kind == EXPECTED[scenario]
    assert found >= (2 if scenario == "arm-payload" else 3), (plan.arm_events, devs)
    assert right >= 2
    assert len(devs) == found  # no deviation outside the loads
    if scenario == "arm-block":  # diff-control reads the joint command and reports the same
        from proprio_logs.api import diff_control_file

        res = diff_control_file(rec)
        arms = [d for d in res.deviations if d.kind in EXPECTED.values()]
        assert [d.kind for d in arms] == [d.kind for d in devs]  # on the classifier's grid: onsets within 0.3 s
        assert all(abs(a.start_ns - d.start_ns) <= 300_000_000 for a, d in zip(arms, devs))


def test_the_joint_command_is_read_in_the_one_open_and_costs_nothing_when_absent(tmp_path, monkeypatch) -> None:
    """`api.open_recording` asks for the joint command beside the wheels; the reader keeps it
    where the file has its topic and drops it where not, from the summary of its one open (no
    second open to look the topic up, none to read again without it), and the arm check then
    returns before building any signal."""
    import proprio_logs.ingest.recording as reading
    from proprio_logs import api
    from proprio_logs.analyze.physical import WHEEL_STREAMS
    from proprio_logs.analyze.physical.joint_model import JOINT_COMMAND, joint_model_for
    from proprio_logs.analyze.physical.joints import arm_deviations

    opened: list[Path] = []
    real = reading.open_source
    monkeypatch.setattr(reading, "open_source", lambda p, *a, **k: opened.append(Path(p)) or real(p, *a, **k))
    if joint_model_for("pepper") is None:
        pytest.skip("no shipped pepper arm model (tools/train_body_model.py --arms pepper)")
    sample = Path(__file__).parents[3] / "sample_logs" / "pepper_interference.mcap"
    bare = api.open_recording(sample, "pepper")
    assert opened == [sample]
    assert set(bare.extras) == set(WHEEL_STREAMS)
    assert arm_deviations(bare, load_profile("pepper"), np.arange(100, dtype=np.int64) * 10**8) is None
    arms = tmp_path / "arms.mcap"
    simulate("pepper", "arm-motions", 7333, arms, duration_s=20.0)
    opened.clear()
    rec = api.open_recording(arms, "pepper")
    assert opened == [arms]
    assert len(rec.extras[JOINT_COMMAND]) >= 10


@pytest.mark.slow
def test_a_joint_commanded_onto_its_stop_is_no_evidence(tmp_path) -> None:
    """A randomised Pepper (dev seed 7406, unit 1) rests its right elbow on its 0.0087 rad stop
    from 111.9 s: the stop, not the motor, holds the forearm, its current drops to a fifth of
    the model's and, counted as evidence, read as a push (a false alarm at 111.6 s). On the stop
    its current residual is no evidence (NaN) and nothing is reported there; the loads are still
    found."""
    from proprio_logs.analyze.physical.joints import STOP_MARGIN_RAD, on_stop
    from proprio_logs.sim.params import Realism

    path = default_joint_path("pepper")
    if path is None:
        pytest.skip("no shipped pepper arm model (tools/train_body_model.py --arms pepper)")
    model = load_joint_model(path)
    seed, rec = 7406, tmp_path / "push.mcap"
    simulate("pepper", "arm-push", seed, rec, realism=Realism(randomise=True, unit=seed % 7 + 1))
    sig = _signals(rec, "pepper")
    stop = on_stop(sig)
    assert stop is not None
    j = sig.names.index("RElbowRoll")
    assert sig.limits is not None and abs(sig.limits[0, j] - 0.0087) < 1e-9
    assert stop[:, j].sum() > 20 and (sig.target[stop[:, j], j] - sig.limits[0, j] < STOP_MARGIN_RAD).all()
    r = joint_residuals(model, sig)
    assert np.isnan(r.z[stop[:, j], j]).all() and np.isfinite(r.z[~stop[:, j] & r.valid, j]).all()
    t0 = T0_NS + seed * 3_600_000_000_000
    devs = joint_check(model, sig)
    _, plan = plan_scenario("pepper", "arm-push", seed, realism=Realism(randomise=True, unit=seed % 7 + 1))
    loads = [(t0 + int(e.t_s * 1e9), t0 + int((e.t_s + e.duration_s + 1.0) * 1e9)) for e in plan.arm_events]
    hits = [[d for d in devs if a - 1_000_000_000 <= d.start_ns < b] for a, b in loads]  # the scorer's "found"
    assert all(hits), (loads, devs)
    assert len(devs) == sum(map(len, hits)), devs  # nothing on the stop, nor anywhere else
