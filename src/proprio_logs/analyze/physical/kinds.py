"""A deviation's kind and observed direction, read from its residuals (no classifier vote).

* commanded motion, the wheels stopped (under `CheckParameters.still_fraction` of the expected
  motion) without having moved in this command and without load: ``ignored-command``, dated from
  the command's start (the body never changed);
* commanded motion, the wheels stopped (not driven backwards: that is a drag) after moving, or
  loaded, or slowed (under `CheckParameters.blocked_fraction`) with the body held back along its
  command (wheels spinning against an obstacle): ``stalled`` (blocked: a collision), dated by the
  wheels' motion (the body's change);
* otherwise an external force, ``interference``: its direction is the body's motion off the
  command, voted by the motion and slip channels that changed (`direction`).
"""

from __future__ import annotations

import numpy as np

from proprio_logs.analyze.kinds import IGNORED, INTERFERENCE, STALLED
from proprio_logs.analyze.physical.detector import Episode
from proprio_logs.analyze.physical.params import CheckParameters
from proprio_logs.analyze.physical.residuals import Residuals

AXIS = {"vx": 0, "ax": 0, "fx": 0, "vy": 1, "ay": 1, "fy": 1, "wz": 2, "tz": 2}
"""Each channel's body axis (`residuals.Residuals.channels`: ``group.axis``)."""


def direction(r: Residuals, eps: list[Episode], h: np.ndarray) -> tuple[int, int]:
    """``(axis, sign)`` of the body's motion off the command: per axis the signed sum of the
    evidence (peak over threshold) of the motion and slip channels that changed (the body moves as
    its wheels do plus what it slips: a wheel yaw and an opposite gyro yaw cancel), the largest;
    without any, the opposite of the load channels' (the wheels push against the force)."""
    votes = np.zeros(3)
    moved = [e for e in eps if r.channels[e.channel].split(".")[0] in ("motion", "slip")]
    if not moved:
        eps = [e for e in eps if r.channels[e.channel].split(".")[0] == "load"] or eps
    for e in moved or eps:
        name = r.channels[e.channel]
        votes[AXIS[name.split(".")[1]]] += (e.sign if moved else -e.sign) * e.peak / h[e.channel]
    axis = int(np.argmax(np.abs(votes)))
    return axis, 1 if votes[axis] > 0 else -1


def classify(
    r: Residuals,
    eps: list[Episode],
    a: int,
    b: int,
    command_start: int,
    params: CheckParameters,
    axis_classes: np.ndarray,
    standing: str,
    h: np.ndarray,
) -> tuple[str, str, int]:
    """``(kind, observed class, onset step)`` of a deviation over steps ``a..b`` (the channels'
    episodes ``eps``, thresholds ``h``) whose command started at ``command_start``;
    ``axis_classes`` from `wheels.axis_labels`."""
    sl = slice(a, b + 1)
    exp = r.expected[sl]
    moving = float(np.nanmedian(np.linalg.norm(exp / r.typical, axis=1))) > 0.5
    if moving:
        e = r.expected[command_start : b + 1] / r.typical
        w = r.wheel_twist[command_start : b + 1] / r.typical
        progress = (w * e).sum(1) / np.maximum((e * e).sum(1), 1e-9)
        inside = progress[a - command_start :]
        stopped = abs(float(np.nanmedian(inside))) < params.still_fraction
        expects = (e * e).sum(1) >= 0.25  # half the typical speed or more: a ratio that means something
        before = slice(0, max(a - command_start, 0) + 1)
        moved_before = bool(((progress[before] > 0.5) & expects[before]).any())
        load = r.group("load")
        loaded = (
            len(load) > 0 and float(np.nanmax(np.nanmedian(np.abs(r.z[sl][:, load]), axis=0))) >= params.loaded_sigmas
        )
        if stopped and not moved_before and not loaded:
            return IGNORED, standing, command_start
        axis, sign = direction(r, eps, h)
        along = np.nanmean(e[a - command_start :], axis=0)  # the commanded motion over the deviation
        against = bool(abs(along[axis]) >= 0.5 and along[axis] * sign < 0)  # held back along it
        slowed = -params.still_fraction < float(np.nanmedian(inside)) < params.blocked_fraction
        if stopped or (slowed and against):  # dated by the body's change: the wheels' motion
            body = [x.onset for x in eps if r.channels[x.channel].startswith("motion.")]
            return STALLED, standing, min(body) if body else a
        observed = axis_classes[axis, int(sign > 0)]
        return INTERFERENCE, observed if observed is not None else standing, a
    axis, sign = direction(r, eps, h)
    observed = axis_classes[axis, int(sign > 0)]
    return INTERFERENCE, observed if observed is not None else standing, a
