"""A deviation's kind and observed direction, read from its residuals (no classifier vote).

* commanded motion, the wheels stopped (under `CheckParameters.still_fraction` of the expected
  motion) without having moved in this command and without load: ``ignored-command``, dated from
  the command's start (the body never changed);
* commanded motion, the wheels stopped after moving, or loaded: ``stalled`` (blocked: a collision);
* otherwise an external force, ``interference``: its direction is the larger (against each axis'
  typical speed) of the body's motion off the command: the wheels' twist minus the expected one,
  plus the slip velocity the IMU adds (its acceleration residual integrated from the onset).
"""

from __future__ import annotations

import numpy as np

from proprio_logs.analyze.kinds import IGNORED, INTERFERENCE, STALLED
from proprio_logs.analyze.physical.params import CheckParameters
from proprio_logs.analyze.physical.residuals import Residuals


def motion_off(r: Residuals, a: int, b: int, dt: float) -> np.ndarray:
    """float64[3]: the mean motion off the command over steps ``a..b`` (vx, vy m/s; wz rad/s)."""
    sl = slice(a, b + 1)
    wheels = np.nanmean(r.wheel_twist[sl] - r.expected[sl], axis=0)
    slip = r.raw[sl][:, r.group("slip")]
    vel = np.nancumsum(np.nan_to_num(slip[:, :2]) * dt, axis=0)
    return np.array([wheels[0] + vel[:, 0].mean(), wheels[1] + vel[:, 1].mean(), wheels[2] + np.nanmean(slip[:, 2])])


def classify(
    r: Residuals, a: int, b: int, command_start: int, params: CheckParameters, axis_classes: np.ndarray, standing: str
) -> tuple[str, str, int]:
    """``(kind, observed class, onset step)`` of a deviation over steps ``a..b`` whose command
    started at ``command_start``; ``axis_classes`` from `legacy.axis_labels`."""
    sl = slice(a, b + 1)
    exp = r.expected[sl]
    moving = float(np.nanmedian(np.linalg.norm(exp / r.typical, axis=1))) > 0.5
    if moving:
        e = r.expected[command_start : b + 1] / r.typical
        w = r.wheel_twist[command_start : b + 1] / r.typical
        progress = (w * e).sum(1) / np.maximum((e * e).sum(1), 1e-9)
        inside = progress[a - command_start :]
        stopped = float(np.nanmedian(inside)) < params.still_fraction
        moved_before = bool((progress[: max(a - command_start, 0) + 1] > 0.5).any())
        load = r.group("load")
        loaded = (
            len(load) > 0 and float(np.nanmax(np.nanmedian(np.abs(r.z[sl][:, load]), axis=0))) >= params.loaded_sigmas
        )
        if stopped and not moved_before and not loaded:
            return IGNORED, standing, command_start
        if stopped:
            return STALLED, standing, a
    off = motion_off(r, a, b, float(np.median(np.diff(r.t_ns))) / 1e9 if len(r.t_ns) > 1 else 0.1)
    axis = int(np.argmax(np.abs(off) / r.typical))
    observed = axis_classes[axis, int(off[axis] > 0)]
    return INTERFERENCE, observed if observed is not None else standing, a
