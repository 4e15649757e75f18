"""Synthetic fused frames with class-dependent signals, for tests and benchmarks without the simulator.

Each activity drives the wheel currents, the base angular velocity and the joints in its own way,
the body follows the command after a random 50-200 ms lag with a smooth ramp (blurred
transitions, as on the real robot), and every attribute carries noise. Not physics: just signals
a classifier must actually learn.
"""

from __future__ import annotations

import numpy as np
import polars as pl

from proprio_logs.profiles import BASE_TWIST, Profile
from proprio_logs.types import FusedFrame


def synthetic_frame(
    profile: Profile,
    *,
    seed: int,
    n_steps: int = 1200,
    move_s: tuple[float, float] = (3.0, 6.0),
    noise: float = 0.15,
    source: str = "",
    trim_s: float | None = None,
) -> FusedFrame:
    """A `FusedFrame` of ``profile`` (10 Hz): a random activity script, lagged body, noisy sensors."""
    rng = np.random.default_rng(seed)
    rate = float(profile.rate_hz)
    dt = 1.0 / rate
    classes = [c for c in profile.classes if c in BASE_TWIST] or list(profile.classes)
    moving = [c for c in classes if c != "standing"]
    # command script: alternate standing and a random move
    cmd: list[str] = []
    while len(cmd) < n_steps:
        cmd += ["standing"] * int(rng.uniform(1.5, 3.0) * rate)
        cmd += [str(rng.choice(moving))] * int(rng.uniform(*move_s) * rate)
    cmd = cmd[:n_steps]
    t = np.arange(n_steps) * dt
    target = np.array([BASE_TWIST.get(c, (0.0, 0.0, 0.0)) for c in cmd])
    # body: command delayed by 50-200 ms then first-order ramp (tau 0.3 s), at 100 Hz
    fine = 10
    tf = np.arange(n_steps * fine) * dt / fine
    lag = rng.uniform(0.05, 0.2)
    idx = np.clip(np.searchsorted(t, tf - lag, side="right") - 1, 0, n_steps - 1)
    tgt_f = target[idx]
    body = np.zeros_like(tgt_f)
    alpha = (dt / fine) / 0.3
    for k in range(1, len(tf)):
        body[k] = body[k - 1] + alpha * (tgt_f[k] - body[k - 1])
    body = body[::fine]
    accel = np.gradient(body, dt, axis=0)
    vx, vy, wz = body.T
    rows: dict[str, np.ndarray] = {}
    fixed = np.random.default_rng(len(profile.attributes))  # the robot: same for every recording
    gait = np.sin(2 * np.pi * 1.5 * t + rng.uniform(0, 6)) * np.abs(body).sum(1)
    for a in profile.attributes:
        base = fixed.normal(0.5, 0.1) + rng.normal(0, 0.01)
        w = fixed.normal(0, 0.05, 3)
        if a.startswith("c_Wheel"):
            ang = {"c_WheelFL": np.pi / 3, "c_WheelFR": -np.pi / 3, "c_WheelB": np.pi}.get(a, 0.0)
            v = (
                0.6 * (vx * np.sin(ang) - vy * np.cos(ang))
                + 0.4 * wz
                + 0.2 * np.sign(vx + vy + wz) * (np.abs(accel).sum(1) > 0.3)
            )
        elif "AngularVelocityZ" in a or a == "GyroscopeZ":
            v = 0.5 * wz
        elif "AccelerationHighX" in a:
            v = 0.3 * accel[:, 0]
        elif "AccelerationHighY" in a:
            v = 0.3 * accel[:, 1]
        elif "OrientationZ" in a or a == "AngleZ":
            v = 0.1 * np.cumsum(wz) * dt
        elif a.startswith("j_") or a.startswith("c_"):
            v = base + body @ w + 0.03 * gait * fixed.normal()
        else:
            v = base + body @ w
        rows[a] = v + rng.normal(0, noise * 0.3, n_steps)
    t_ns = (np.arange(n_steps, dtype=np.int64) * int(round(1e9 / rate))) + 1_000_000_000
    trim = profile.trim_s if trim_s is None else trim_s
    change = np.flatnonzero(np.array(cmd[1:]) != np.array(cmd[:-1])) + 1
    near = np.zeros(n_steps, dtype=bool)
    for c in change:
        near |= np.abs(t - t[c]) < trim
    valid = np.ones(n_steps, dtype=bool)
    gap = rng.integers(n_steps // 4, 3 * n_steps // 4)
    valid[gap : gap + 3] = False  # one short sensor gap
    for a in profile.attributes:
        rows[a] = np.where(valid, rows[a], np.nan)
    df = pl.DataFrame(
        {"t_ns": t_ns, **rows, "valid": valid, "commanded": cmd, "near_transition": near},
        schema_overrides={"t_ns": pl.Int64, "commanded": pl.Utf8},
    )
    return FusedFrame(
        df=df,
        attributes=tuple(profile.attributes),
        rate_hz=rate,
        profile_name=profile.name,
        profile_hash=profile.hash,
        source=source or f"synthetic-{profile.name}-{seed}",
    )
