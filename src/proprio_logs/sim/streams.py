"""Sensor streams as a real robot publishes them, sampled from the simulated truth.

Each stream has its native rate, its own phase, timing jitter and a few lost readings; values
get encoder quantisation, current offsets/noise/quantisation, and IMU noise, bias and drift.
Messages are dicts in ROS 2 field layout, ready for `RecordingWriter.write`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proprio_logs.sim.params import Realism

ENCODER_STEP = 2 * np.pi / 4096  # rad, 12-bit magnetic encoder
HAND_STEP = 1.0 / 256


@dataclass(frozen=True)
class Outgoing:
    """One message to write: reading time ``t_ns`` (header stamp), ``log_ns`` (arrival)."""

    log_ns: int
    topic: str
    msgtype: str
    t_ns: int
    msg: dict


def reading_times(rng: np.random.Generator, end_s: float, rate_hz: float, realism: Realism) -> np.ndarray:
    """Reading times (s) in ``[0, end_s)``: own phase, jitter, a few dropped samples; sorted."""
    period = 1.0 / rate_hz
    t = rng.uniform(0, period) + np.arange(0.0, end_s, period)
    t = t + np.clip(rng.normal(0.0, realism.jitter_s, len(t)), -0.3 * period, 0.3 * period)
    keep = rng.random(len(t)) >= realism.drop_prob
    t = t[keep & (t > 0) & (t < end_s)]
    return t


def sample(t_grid: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of float64[n, d] ``values`` on ``t_grid`` at times ``t``."""
    idx = np.clip(np.searchsorted(t_grid, t) - 1, 0, len(t_grid) - 2)
    w = ((t - t_grid[idx]) / (t_grid[idx + 1] - t_grid[idx]))[:, None]
    w = np.clip(w, 0.0, 1.0)
    return values[idx] * (1 - w) + values[idx + 1] * w


def quantise(x: np.ndarray, step: float | np.ndarray) -> np.ndarray:
    return np.round(x / step) * step


def transport_delay_ns(rng: np.random.Generator, n: int) -> np.ndarray:
    """Publish-to-log delay: 1 ms plus an exponential tail (mean 1.5 ms), int64 ns."""
    return (1e6 + rng.exponential(1.5e6, n)).astype(np.int64)


def _stamp(t_ns: int) -> dict:
    return {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}


def _to_ns(t0_ns: int, t: np.ndarray) -> np.ndarray:
    return t0_ns + np.round(t * 1e9).astype(np.int64)


def joint_state_messages(
    topic: str,
    t0_ns: int,
    t: np.ndarray,
    names: tuple[str, ...],
    rng: np.random.Generator,
    *,
    position: np.ndarray | None = None,
    velocity: np.ndarray | None = None,
    effort: np.ndarray | None = None,
    frame_id: str = "",
) -> list[Outgoing]:
    """JointState messages at times ``t`` (s); each given array is float64[n, len(names)]."""
    t_ns = _to_ns(t0_ns, t)
    log = t_ns + transport_delay_ns(rng, len(t))
    out = []
    names_l = list(names)
    for k in range(len(t)):
        msg: dict = {"header": {"stamp": _stamp(t_ns[k]), "frame_id": frame_id}, "name": names_l}
        if position is not None:
            msg["position"] = position[k]
        if velocity is not None:
            msg["velocity"] = velocity[k]
        if effort is not None:
            msg["effort"] = effort[k]
        out.append(Outgoing(int(log[k]), topic, "sensor_msgs/msg/JointState", int(t_ns[k]), msg))
    return out


def imu_messages(
    topic: str,
    t0_ns: int,
    t: np.ndarray,
    quat_wxyz: np.ndarray,
    gyro: np.ndarray,
    acc: np.ndarray,
    rng: np.random.Generator,
    frame_id: str,
) -> list[Outgoing]:
    """sensor_msgs/Imu messages at times ``t`` (s) from float64[n, 4] / [n, 3] / [n, 3]."""
    t_ns = _to_ns(t0_ns, t)
    log = t_ns + transport_delay_ns(rng, len(t))
    out = []
    for k in range(len(t)):
        w, x, y, z = quat_wxyz[k]
        msg = {
            "header": {"stamp": _stamp(t_ns[k]), "frame_id": frame_id},
            "orientation": {"x": float(x), "y": float(y), "z": float(z), "w": float(w)},
            "orientation_covariance": np.full(9, 0.0),
            "angular_velocity": {"x": float(gyro[k, 0]), "y": float(gyro[k, 1]), "z": float(gyro[k, 2])},
            "angular_velocity_covariance": np.full(9, 0.0),
            "linear_acceleration": {"x": float(acc[k, 0]), "y": float(acc[k, 1]), "z": float(acc[k, 2])},
            "linear_acceleration_covariance": np.full(9, 0.0),
        }
        out.append(Outgoing(int(log[k]), topic, "sensor_msgs/msg/Imu", int(t_ns[k]), msg))
    return out


def imu_imperfections(
    rng: np.random.Generator,
    t: np.ndarray,
    quat: np.ndarray,
    gyro: np.ndarray,
    acc: np.ndarray,
    realism: Realism,
    *,
    gyro_bias: np.ndarray,
    acc_bias: np.ndarray,
    grade: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Noise, the unit's constant bias and random-walk drift on gyro and accelerometer; the
    orientation gets a slowly drifting heading error and small tilt noise. ``grade`` multiplies
    the noise (a cheaper IMU: > 1). Returns (quat, gyro, acc)."""
    n, s = len(t), realism.noise * grade
    dt = np.diff(t, prepend=t[0])
    gyro_drift = np.cumsum(rng.normal(0, 3e-4, (n, 3)) * np.sqrt(np.maximum(dt, 1e-6))[:, None], axis=0)
    g = gyro + gyro_bias + gyro_drift + rng.normal(0, 0.006 * s, (n, 3))
    a = acc + acc_bias + rng.normal(0, 0.04 * s, (n, 3))
    yaw_err = rng.normal(0, 0.001) * t + np.cumsum(rng.normal(0, 2e-4, n))
    half = yaw_err / 2
    dq = np.stack([np.cos(half), np.zeros(n), np.zeros(n), np.sin(half)], axis=1)
    q = _quat_mul(dq, quat) + rng.normal(0, 0.0008 * s, (n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q *= np.sign(q[:, :1] + 1e-12)  # w >= 0, as most drivers publish
    return q, g, a


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


def currents(
    rng: np.random.Generator,
    tau: np.ndarray,
    amps_per_nm: np.ndarray,
    step: np.ndarray,
    realism: Realism,
    *,
    offset: np.ndarray,
) -> np.ndarray:
    """Motor currents (A) float64[n, J] from actuator torques: proportional, signed, plus the
    unit's per-motor ``offset``, noise (absolute and proportional) and the sensor's quantisation."""
    n, j = tau.shape
    i = tau * amps_per_nm[None, :]
    i = i + offset[None, :] + rng.normal(0, 0.05 * realism.noise, (n, j)) * (1 + np.abs(i))
    return quantise(i, step[None, :])


def string_message(topic: str, t0_ns: int, t_s: float, text: str) -> Outgoing:
    t_ns = int(t0_ns + round(t_s * 1e9))
    return Outgoing(t_ns, topic, "std_msgs/msg/String", t_ns, {"data": text})


def twist_messages(topic: str, t0_ns: int, t: np.ndarray, twist: np.ndarray, frame_id: str = "world") -> list[Outgoing]:
    """geometry_msgs/TwistStamped (vx, vy, wz from float64[n, 3])."""
    t_ns = _to_ns(t0_ns, t)
    return [
        Outgoing(
            int(t_ns[k]),
            topic,
            "geometry_msgs/msg/TwistStamped",
            int(t_ns[k]),
            {
                "header": {"stamp": _stamp(t_ns[k]), "frame_id": frame_id},
                "twist": {
                    "linear": {"x": float(twist[k, 0]), "y": float(twist[k, 1]), "z": 0.0},
                    "angular": {"x": 0.0, "y": 0.0, "z": float(twist[k, 2])},
                },
            },
        )
        for k in range(len(t))
    ]
