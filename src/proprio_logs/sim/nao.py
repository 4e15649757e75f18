"""Nao physics (less faithful than Pepper): a scripted gait under position servos.

The torso follows the commanded path (with the gait's lateral sway, bob, lean, per-step rocking
and foot-strike jolts) through stiff torso servos; the legs run a scripted step pattern per
direction (stride in hip pitch for forward/backward, in hip roll for sideways, hip yaw-pitch for
turns) and the arms swing; each stance foot is pushed up with its share of the body weight, so
leg torques (currents) and the torso IMU show the gait. Not a balance controller: nothing here
can fall over.
"""

from __future__ import annotations

import math

import numpy as np

from proprio_logs.sim.arm_events import ArmLoads
from proprio_logs.sim.arm_motions import arm_targets
from proprio_logs.sim.nao_model import REST, TIMESTEP, TORQUE_LIMIT, TORSO_JOINTS, joint_sensor, nao_mjcf
from proprio_logs.sim.params import NaoParams, Realism
from proprio_logs.sim.pepper import StateLog, TrueState
from proprio_logs.sim.scenarios import Plan, command_profile

__all__ = ["TORQUE_LIMIT", "gait_targets", "run_nao"]


def _lag(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    from scipy.signal import lfilter

    a = math.exp(-dt / tau)
    return lfilter([1 - a], [1.0, -a], x, axis=0)


def gait_targets(
    t: np.ndarray, cmd: np.ndarray, p: NaoParams, realism: Realism, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joint targets float64[n, 25] (profile order), torso targets float64[n, 6], the world
    path twist float64[n, 3] with heading float64[n], and stance weights float64[n, 2] (L, R)."""
    names = joint_sensor().names
    idx = {j: k for k, j in enumerate(names)}
    dt = t[1] - t[0]
    rel = cmd / np.array([p.speed, p.speed, p.yaw_rate])[None, :]
    env = np.clip(_lag(np.abs(rel).max(axis=1), dt, 0.25), 0.0, 1.0)  # gait envelope 0..1
    dirn = _lag(np.sign(rel) * (np.abs(rel) > 0.05), dt, 0.2)  # smoothed direction
    # Irregular steps: the step rate and the step size wander (+-10%, +-25%) from step to step.
    knots = np.arange(0.0, t[-1] + 2 * p.step_period, p.step_period)
    rate = 1.0 + 0.1 * np.interp(t, knots, rng.uniform(-1, 1, len(knots)))
    size = 1.0 + 0.25 * np.interp(t, knots, rng.uniform(-1, 1, len(knots)))
    phase = 2 * math.pi * np.cumsum(np.where(env > 0.02, rate, 0.0)) * dt / (2 * p.step_period)
    s, c = np.sin(phase), np.cos(phase)
    env = env * size
    swing_l, swing_r = np.clip(s, 0, None) * env, np.clip(-s, 0, None) * env

    rest = np.array([REST[j] for j in names]) + np.asarray(p.posture)
    coarse = np.arange(0.0, t[-1] + 1.0, 0.5)
    walk = np.cumsum(rng.normal(0, 1, (len(coarse), len(names))), axis=0)
    walk -= walk.mean(axis=0)
    walk *= 0.5 * realism.posture_wander_sd / max(float(walk.std()), 1e-9)
    tq = rest[None, :] + np.stack([np.interp(t, coarse, walk[:, k]) for k in range(len(names))], axis=1)

    fx, fy, fw = dirn[:, 0] * env, dirn[:, 1] * env, dirn[:, 2] * env
    stride, side, turn, h = 0.25, 0.12, 0.35, p.step_height
    for side_name, sw, sgn in (("L", swing_l, 1.0), ("R", swing_r, -1.0)):
        tq[:, idx[side_name + "HipPitch"]] += sgn * stride * fx * c - 0.5 * h * sw
        tq[:, idx[side_name + "KneePitch"]] += h * sw
        tq[:, idx[side_name + "AnklePitch"]] += -0.5 * h * sw - sgn * 0.5 * stride * fx * c
        tq[:, idx[side_name + "HipRoll"]] += sgn * side * fy * c
        tq[:, idx[side_name + "AnkleRoll"]] += -sgn * side * fy * c
        tq[:, idx[side_name + "ShoulderPitch"]] += -sgn * p.arm_swing * fx * c
    tq[:, idx["LHipYawPitch"]] += -turn * fw * swing_l
    tq[:, idx["HeadYaw"]] += 0.15 * fw
    lo, hi = np.array(joint_sensor().lo), np.array(joint_sensor().hi)
    tq = np.clip(tq, lo, hi)

    yaw = np.cumsum(cmd[:, 2]) * dt
    cw, sw_ = np.cos(yaw), np.sin(yaw)
    vxw = cw * cmd[:, 0] - sw_ * cmd[:, 1]
    vyw = sw_ * cmd[:, 0] + cw * cmd[:, 1]
    x, y = np.cumsum(vxw) * dt, np.cumsum(vyw) * dt
    sway = -0.012 * env * s  # towards the stance foot
    # Each step lands a little differently: the torso rocks by a random roll/pitch per step and
    # drops by a random jolt at each foot strike (every half gait cycle), felt by the IMU only
    # while walking and independent of the direction.
    gait = np.clip(env, 0.0, 1.0)
    strikes = phase / math.pi
    k = np.floor(strikes).astype(np.int64)
    n_steps_ = int(k.max()) + 2
    rock = rng.normal(0.0, p.rock, (n_steps_, 2))
    frac = strikes - k
    wobble = (rock[k] * (1 - frac)[:, None] + rock[k + 1] * frac[:, None]) * gait[:, None]
    jolt = p.jolt * rng.uniform(0.5, 1.5, n_steps_)[k] * np.clip(1.0 - frac / 0.15, 0.0, None) * gait
    torso = np.stack(
        [
            x - sw_ * sway,
            y + cw * sway,
            -0.006 * env * np.abs(s) - jolt,
            yaw,
            0.04 * env * s + wobble[:, 0],
            p.lean * fx + 0.01 * env + wobble[:, 1],
        ],
        axis=1,
    )
    stance = np.stack([0.5 - 0.5 * np.minimum(env, 1) * s, 0.5 + 0.5 * np.minimum(env, 1) * s], axis=1)
    return tq, torso, np.stack([vxw, vyw, cmd[:, 2]], axis=1), np.clip(stance, 0, 1)


def run_nao(plan: Plan, p: NaoParams, realism: Realism, rng: np.random.Generator) -> TrueState:
    """Simulate the plan on the Nao-like model; state logged every `LOG_EVERY` steps."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(nao_mjcf(p.joint_friction_scale))
    data = mujoco.MjData(model)
    names = joint_sensor().names
    qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in names])
    vadr = np.array([model.jnt_dofadr[model.joint(j).id] for j in names])
    act = np.array([model.actuator(j).id for j in names])
    tact = np.array([model.actuator(j).id for j in TORSO_JOINTS])
    tq_adr = np.array([model.jnt_qposadr[model.joint(j).id] for j in TORSO_JOINTS])

    n_steps = int(math.ceil(plan.end_s / TIMESTEP))
    t_steps = np.arange(n_steps) * TIMESTEP
    cmd = command_profile(plan, t_steps, speed=p.speed, yaw_rate=p.yaw_rate, accel=p.accel, yaw_accel=p.yaw_accel)
    jt, torso, path_twist, stance = gait_targets(t_steps, cmd, p, realism, rng)
    if plan.arms:
        jt = np.clip(arm_targets(names, t_steps, plan.arms, jt), joint_sensor().lo, joint_sensor().hi)
    arm_loads = None
    if plan.arm_events:
        arm_loads = ArmLoads(model, plan.arm_events, TIMESTEP)
    ctrl = np.zeros((n_steps, model.nu))
    ctrl[:, act] = jt
    ctrl[:, tact] = torso
    weight = float(model.body_subtreemass[model.body("torso").id]) * 9.81
    feet = (model.body("L_foot").id, model.body("R_foot").id)
    force = stance * weight

    data.qpos[qadr] = jt[0]
    data.qpos[tq_adr] = torso[0]
    mujoco.mj_forward(model, data)
    log = StateLog(model, n_steps, TIMESTEP)
    xfrc, fl, fr = data.xfrc_applied, feet[0], feet[1]
    step = mujoco.mj_step
    for i in range(n_steps):
        data.ctrl[:] = ctrl[i]
        xfrc[fl, 2] = force[i, 0]
        xfrc[fr, 2] = force[i, 1]
        if arm_loads is not None:
            arm_loads.apply(i, data)
        step(model, data)
        log.take(i, data)
    sel = log.steps
    return log.truth(names, qadr, vadr, act, twist=path_twist[sel], yaw=torso[sel, 3], cmd=cmd[sel], target=jt[sel])
