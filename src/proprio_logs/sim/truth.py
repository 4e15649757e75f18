"""Ground truth: what the body actually did, from the true base twist.

The activity is the dominant component of the body-frame twist, each normalised by the
commanded speed of its kind; below ``threshold`` of it the body is ``standing``. It differs from
the command during start latency and ramps, while dragged, when a command is ignored, and when
an obstacle stops the base.
"""

from __future__ import annotations

import numpy as np


def body_twist(twist_world: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """float64[n, 3] body-frame (vx forward, vy left, wz) from the world-frame twist."""
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = twist_world[:, 0], twist_world[:, 1]
    return np.stack([c * vx + s * vy, -s * vx + c * vy, twist_world[:, 2]], axis=1)


def actual_activity(
    twist_world: np.ndarray, yaw: np.ndarray, *, speed: float, yaw_rate: float, threshold: float = 0.15
) -> np.ndarray:
    """Activity label per row (object array of class names) from the true twist."""
    b = body_twist(twist_world, yaw)
    norm = np.abs(b) / np.array([speed, speed, yaw_rate])[None, :]
    k = np.argmax(norm, axis=1)
    sign = np.sign(b[np.arange(len(b)), k])
    names = np.array([["backward", "forward"], ["right", "left"], ["rotate_cw", "rotate_ccw"]], dtype=object)
    out = names[k, (sign > 0).astype(int)]
    out[norm.max(axis=1) < threshold] = "standing"
    return out


ARM_KIND = {"push": "pushed", "block": "blocked", "payload": "payload"}
"""The deviation kind (`analyze.kinds`) each simulated arm load (`sim.arm_events`) is."""


def arm_truth(plan: object) -> list[tuple[float, float, str, str]]:
    """``(start_s, end_s, deviation kind, arm)`` of each load on an arm of a plan (`Plan.arm_events`):
    from the force's start to its end, seconds from the recording's start."""
    return [(e.t_s, e.end_s, ARM_KIND[e.kind], e.arm) for e in getattr(plan, "arm_events", ())]
