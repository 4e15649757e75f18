"""External loads on an arm while it moves: a push, a block, a payload (ground truth of issue 23's arms).

Each `ArmEvent` is a force on one arm's wrist body, applied through MuJoCo's ``xfrc_applied``:

* ``push``: a horizontal force of constant world direction (a person pushing the arm away),
  ramped in and out over `RAMP_S`;
* ``block``: a stiff spring holding the wrist where it was when the event began (the arm ran into
  something or is held), capped at ``max_force``: the arm keeps being commanded, its joints stop
  and their servos load up;
* ``payload``: a downward force ``mass * g`` (the hand picked up something heavier than planned):
  the motion goes on, the currents carry the weight.

The events start inside a motion (the arms moving as commanded) and end before the next one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from proprio_logs.sim.arm_motions import MOTION_S, MOTIONS, ArmMove

ARM_KINDS = ("push", "block", "payload")
RAMP_S = 0.3
EVENTS_PER_RECORDING = 3
# Per robot: push force (N), block spring (N/m) and its cap (N), payload mass (kg); the
# servos' strengths differ by ~4x (`pepper_model.SERVO`, `nao_model.SERVO`).
STRENGTH = {
    "pepper": {"push": (15.0, 25.0), "block": (2000.0, 60.0), "payload": (0.4, 0.8)},
    "nao": {"push": (4.0, 6.0), "block": (600.0, 15.0), "payload": (0.12, 0.25)},
}


@dataclass(frozen=True)
class ArmEvent:
    """A load on ``arm`` (``"L"``/``"R"``) from ``t_s`` for ``duration_s``; ``force``: world N of a
    push or a payload; ``stiffness``/``max_force``: a block's spring."""

    kind: str
    arm: str
    t_s: float
    duration_s: float
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    stiffness: float = 0.0
    max_force: float = 0.0

    @property
    def end_s(self) -> float:
        return self.t_s + self.duration_s

    def describe(self) -> str:
        if self.kind == "push":
            return f"a person pushes the {self.arm} arm with {math.hypot(*self.force[:2]):.0f} N"
        if self.kind == "block":
            return f"the {self.arm} arm is blocked (held where it is)"
        return f"the {self.arm} hand carries {-self.force[2] / 9.81:.2f} kg"


def moving_arms(motion: str) -> tuple[str, ...]:
    """The arms a motion moves (``"L"``, ``"R"``)."""
    left, right = MOTIONS[motion]
    return tuple(a for a, keys in (("L", left), ("R", right)) if len(keys) > 1)


def build_arm_events(
    robot: str, kind: str, moves: tuple[ArmMove, ...], rng: np.random.Generator, n: int = EVENTS_PER_RECORDING
) -> tuple[ArmEvent, ...]:
    """``n`` events of ``kind`` in distinct, well separated motions of ``moves``: each from 0.2-0.8 s
    after its motion starts (the arm moving out of its rest pose, `arm_motions.MOTIONS`' first
    keyframes) for 2-3 s (a payload 3-4.5 s), on an arm the motion moves."""
    lo, hi = STRENGTH[robot][kind]
    slots = np.sort(rng.choice(np.arange(1, len(moves) - 1, 2), size=min(n, (len(moves) - 1) // 2), replace=False))
    out = []
    for i in slots.tolist():
        m = moves[i]
        arm = str(rng.choice(moving_arms(m.motion)))
        start = m.t_s + m.latency_s + float(rng.uniform(0.2, 0.8))
        dur = float(rng.uniform(3.0, 4.5) if kind == "payload" else rng.uniform(2.0, 3.0))
        dur = min(dur, m.t_s + MOTION_S - start)
        if kind == "push":
            a = float(rng.uniform(0.0, 2 * math.pi))
            f = float(rng.uniform(lo, hi))
            out.append(ArmEvent(kind, arm, start, dur, (f * math.cos(a), f * math.sin(a), 0.0)))
        elif kind == "payload":
            out.append(ArmEvent(kind, arm, start, dur, (0.0, 0.0, -9.81 * float(rng.uniform(lo, hi)))))
        else:
            out.append(ArmEvent(kind, arm, start, dur, stiffness=lo, max_force=hi))
    return tuple(out)


class ArmLoads:
    """Applies `ArmEvent`s in a physics loop: `apply` once per step, before ``mj_step``."""

    def __init__(self, model: object, events: tuple[ArmEvent, ...], timestep: float, body: str = "{arm}_wrist"):
        self.events = events
        self.dt = timestep
        self.windows = [
            (int(e.t_s / timestep), int(e.end_s / timestep), model.body(body.format(arm=e.arm)).id, e)  # type: ignore[attr-defined]
            for e in events
        ]
        self.lo = min((w[0] for w in self.windows), default=0)
        self.hi = max((w[1] for w in self.windows), default=0)
        self.anchor: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def apply(self, i: int, data: object) -> None:
        if i < self.lo or i > self.hi:
            return
        xfrc, xpos = data.xfrc_applied, data.xipos  # type: ignore[attr-defined]
        for k, (a, b, body, e) in enumerate(self.windows):
            if i == b:
                xfrc[body, :3] = 0.0
            if not a <= i < b:
                continue
            ramp = min(1.0, (i - a) * self.dt / RAMP_S, (b - i) * self.dt / RAMP_S)
            if e.kind != "block":
                xfrc[body, :3] = ramp * np.asarray(e.force)
                continue
            x = xpos[body].copy()
            if k not in self.anchor:
                self.anchor[k] = (x, x)
            x0, prev = self.anchor[k]
            v = (x - prev) / self.dt
            self.anchor[k] = (x0, x)
            f = -e.stiffness * (x - x0) - 0.05 * e.stiffness * v
            norm = float(np.linalg.norm(f))
            if norm > e.max_force:
                f *= e.max_force / norm
            xfrc[body, :3] = min(1.0, (b - i) * self.dt / RAMP_S) * f
