"""The base's signals on the prediction grid, as the body model reads them.

Per grid step: the commanded unit twist (the annotation's class through ``profile.base_twist``),
the wheel velocities (mean over the step, from the 50 Hz joint states), the wheel currents, and
the IMU's motion: linear acceleration with gravity rotated out (body frame, x and y) and the yaw
rate. Nothing here is fitted; `body_model` learns how they relate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proprio_logs.analyze.physical.wheels import on_grid, rotate_into_body, wheel_currents, wheel_joints, wheels_from
from proprio_logs.fusion.preprocess import quaternion_signs
from proprio_logs.profiles import Profile
from proprio_logs.types import Predictions, Recording


@dataclass(frozen=True)
class BaseSignals:
    """float64 arrays on the grid ``t_ns`` (n steps); NaN rows where a sensor has no value."""

    t_ns: np.ndarray
    command: np.ndarray
    """[n, 3] unit twist (vx, vy, wz) of the commanded class; NaN where it is no class."""
    wheels: np.ndarray
    """[n, k] wheel velocities, rad/s."""
    currents: np.ndarray | None
    """[n, k] wheel currents (the profile's effort sensor), None where the robot records none."""
    accel: np.ndarray
    """[n, 2] the base's own linear acceleration (gravity removed), body frame, m/s^2."""
    gyro: np.ndarray
    """[n] yaw rate, rad/s."""

    @property
    def rate_hz(self) -> float:
        return 1e9 / float(np.median(np.diff(self.t_ns))) if len(self.t_ns) > 1 else 10.0

    @property
    def valid(self) -> np.ndarray:
        """bool[n]: every signal present."""
        ok = np.isfinite(self.command).all(1) & np.isfinite(self.wheels).all(1)
        ok &= np.isfinite(self.accel).all(1) & np.isfinite(self.gyro)
        if self.currents is not None:
            ok &= np.isfinite(self.currents).all(1)
        return ok


def _step_mean(t: np.ndarray, ts: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Mean of the readings ``v`` [m, k] at ``ts`` over each grid step (t - dt, t], by the
    trapezoid rule on their linear interpolation; NaN outside the readings' span."""
    x = ts.astype(np.float64) / 1e9
    area = np.concatenate([np.zeros((1, v.shape[1])), np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(x)[:, None], 0)])
    g = t.astype(np.float64) / 1e9
    dt = float(np.median(np.diff(g))) if len(g) > 1 else 0.1
    hi = np.stack([np.interp(g, x, area[:, k], left=np.nan, right=np.nan) for k in range(v.shape[1])], 1)
    lo = np.stack([np.interp(g - dt, x, area[:, k], left=np.nan, right=np.nan) for k in range(v.shape[1])], 1)
    return (hi - lo) / dt


def command_twist(pred: Predictions, twist: dict[str, tuple[float, float, float]]) -> np.ndarray:
    """float64[n, 3]: the unit twist of each step's commanded class (NaN: no class)."""
    out = np.full((len(pred), 3), np.nan)
    if pred.commanded is None:
        return out
    cmd = np.asarray(pred.commanded, dtype=object)
    for name, v in twist.items():
        out[cmd == name] = v
    return out


def base_signals(recording: Recording, profile: Profile, pred: Predictions, *, imu: str = "imu") -> BaseSignals | None:
    """The `BaseSignals` of a recording on the grid of ``pred``; None without wheels, wheel
    velocities, an IMU with orientation, or a commanded activity."""
    if pred.commanded is None or wheel_joints(profile) is None:
        return None
    wheels = wheels_from(recording)
    s = recording.streams.get(imu)
    need = [f"linear_acceleration.{c}" for c in "xyz"] + [f"orientation.{c}" for c in "wxyz"] + ["angular_velocity.z"]
    if wheels is None or s is None or any(f not in s.fields for f in need) or len(s) < 20 or len(pred) < 20:
        return None
    t = np.asarray(pred.t_ns, dtype=np.int64)
    acc = on_grid(t, s.t_ns, np.stack([s.column(f"linear_acceleration.{c}") for c in "xyz"], 1))
    q_raw = np.stack([s.column(f"orientation.{c}") for c in "wxyz"], 1)
    q = on_grid(t, s.t_ns, q_raw * quaternion_signs(q_raw)[:, None])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    g = float(np.nanmedian(np.linalg.norm(acc, axis=1)))
    lin = acc - rotate_into_body(np.nan_to_num(q), np.tile([0.0, 0.0, g], (len(t), 1)))
    gyro = on_grid(t, s.t_ns, s.column("angular_velocity.z")[:, None])[:, 0]
    cur = wheel_currents(recording, profile)
    return BaseSignals(
        t,
        command_twist(pred, profile.base_twist),
        _step_mean(t, *wheels),
        None if cur is None else on_grid(t, *cur),
        lin[:, :2],
        gyro,
    )
