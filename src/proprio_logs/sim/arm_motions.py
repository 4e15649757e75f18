"""The arm-motion scenario of the method's experiment 1: 20 one- and two-arm motions of Pepper.

Each motion is 7 s of keyframed arm poses (`MOTIONS`), eased between keyframes (smoothstep).
Six pairs share their keyframes up to 4 s and part only then, so a classifier cannot tell
them apart before about the 40th reading at 10 Hz. Every repetition varies as a real robot
does: its speed (x0.9-1.1), its start latency, its start posture (an offset per arm joint) and
the servos' wander and the sensors' noise and biases (as every scenario).

A motion's annotation (its name, on the annotation topic) lasts `MOTION_S`; the arm holds its
last pose until then, and returns to rest during the following `REST_S` of ``standing``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MOTION_S = 7.0
REST_S = 2.0
ROUNDS = 5
"""Each motion this many times per recording (in a new random order each round)."""
SPEED = (0.9, 1.1)
LATENCY_S = (0.05, 0.2)
POSTURE_SD = 0.05  # rad, start-posture offset per repetition and arm joint

ARM = ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll", "WristYaw")
# Left-arm poses (rad), in `ARM` order; the right arm mirrors roll and yaw.
POSES: dict[str, tuple[float, float, float, float, float]] = {
    "rest": (1.56, 0.14, -1.22, -0.52, 0.0),
    "forward": (0.0, 0.1, -1.2, -0.1, 0.0),
    "forward_in": (0.0, 0.02, -1.2, -0.3, 0.0),
    "up": (-1.4, 0.2, -1.2, -0.1, 0.0),
    "side": (0.3, 1.3, -1.2, -0.1, 0.0),
    "bent": (0.5, 0.3, -1.2, -1.4, 0.0),
    "bent_in": (0.5, 0.3, -1.2, -1.4, 1.4),
    "bent_out": (0.5, 0.3, -1.2, -1.4, -1.4),
    "wave_a": (-0.6, 0.9, -1.4, -1.0, 0.0),
    "wave_b": (-0.6, 0.9, -1.4, -0.3, 0.0),
    "hip": (1.2, 0.6, -1.9, -1.3, 0.0),
}
Keys = tuple[tuple[float, str], ...]
REST: Keys = ((0.0, "rest"),)
WAVE: Keys = ((0.0, "rest"), (1.0, "wave_a"), (2.0, "wave_b"), (3.0, "wave_a"), (4.0, "wave_b"))
UP_HOLD: Keys = ((0.0, "rest"), (2.0, "up"), (4.0, "up"))
FWD_HOLD: Keys = ((0.0, "rest"), (2.0, "forward"), (4.0, "forward"))
SIDE_HOLD: Keys = ((0.0, "rest"), (2.0, "side"), (4.0, "side"))
BENT_HOLD: Keys = ((0.0, "rest"), (2.0, "bent"), (4.0, "bent"))
CLAP: Keys = ((0.0, "rest"), (2.0, "forward"), (3.0, "forward_in"), (4.0, "forward"))

# name -> (left keyframes, right keyframes); times in s of the 7 s motion at nominal speed.
MOTIONS: dict[str, tuple[Keys, Keys]] = {
    # six pairs that share their first 4 s
    "left_up_then_down": (UP_HOLD + ((6.0, "rest"),), REST),
    "left_up_then_side": (UP_HOLD + ((6.0, "side"),), REST),
    "right_forward_then_up": (REST, FWD_HOLD + ((6.0, "up"),)),
    "right_forward_then_bend": (REST, FWD_HOLD + ((6.0, "bent"),)),
    "both_side_then_up": (SIDE_HOLD + ((6.0, "up"),), SIDE_HOLD + ((6.0, "up"),)),
    "both_side_then_forward": (SIDE_HOLD + ((6.0, "forward"),), SIDE_HOLD + ((6.0, "forward"),)),
    "left_wave_long": (WAVE + ((5.0, "wave_a"), (6.0, "wave_b"), (7.0, "wave_a")), REST),
    "left_wave_short": (WAVE + ((5.5, "rest"),), REST),
    "left_bend_then_twist": (BENT_HOLD + ((5.0, "bent_in"), (6.0, "bent_out"), (7.0, "bent")), REST),
    "left_bend_then_forward": (BENT_HOLD + ((6.0, "forward"),), REST),
    "clap": (
        CLAP + ((5.0, "forward_in"), (6.0, "forward"), (7.0, "rest")),
        CLAP + ((5.0, "forward_in"), (6.0, "forward"), (7.0, "rest")),
    ),
    "both_forward_then_down": (CLAP + ((6.0, "rest"),), CLAP + ((6.0, "rest"),)),
    # eight of their own
    "left_side": (((0.0, "rest"), (2.5, "side"), (5.0, "side"), (7.0, "rest")), REST),
    "right_side": (REST, ((0.0, "rest"), (2.5, "side"), (5.0, "side"), (7.0, "rest"))),
    "right_wave": (
        REST,
        (
            (0.0, "rest"),
            (1.0, "wave_a"),
            (2.0, "wave_b"),
            (3.0, "wave_a"),
            (4.0, "wave_b"),
            (5.0, "wave_a"),
            (6.5, "rest"),
        ),
    ),
    "hands_on_hips": (
        ((0.0, "rest"), (2.5, "hip"), (5.0, "hip"), (7.0, "rest")),
        ((0.0, "rest"), (2.5, "hip"), (5.0, "hip"), (7.0, "rest")),
    ),
    "left_forward_right_up": (
        ((0.0, "rest"), (3.0, "forward"), (6.0, "forward")),
        ((0.0, "rest"), (3.0, "up"), (6.0, "up")),
    ),
    "alternate_arms": (((0.0, "rest"), (1.5, "up"), (3.5, "rest")), ((0.0, "rest"), (3.5, "up"), (5.5, "rest"))),
    "right_up": (REST, ((0.0, "rest"), (2.5, "up"), (5.0, "up"), (7.0, "rest"))),
    "both_up_down": (
        ((0.0, "rest"), (2.0, "up"), (3.5, "up"), (5.0, "rest")),
        ((0.0, "rest"), (2.0, "up"), (3.5, "up"), (5.0, "rest")),
    ),
}
SHARED_PREFIX = (
    ("left_up_then_down", "left_up_then_side"),
    ("right_forward_then_up", "right_forward_then_bend"),
    ("both_side_then_up", "both_side_then_forward"),
    ("left_wave_long", "left_wave_short"),
    ("left_bend_then_twist", "left_bend_then_forward"),
    ("clap", "both_forward_then_down"),
)
"""The pairs whose keyframes agree for the first 4 s."""


@dataclass(frozen=True)
class ArmMove:
    """One repetition: ``motion`` annotated at ``t_s``, started ``latency_s`` later at ``speed``
    (x nominal), from the rest posture offset by ``offset`` (rad per arm joint, left then right)."""

    t_s: float
    motion: str
    latency_s: float
    speed: float
    offset: tuple[float, ...]


def _mirror(pose: tuple[float, ...]) -> np.ndarray:
    sp, sr, ey, er, wy = pose
    return np.array([sp, -sr, -ey, -er, -wy])


def _track(keys: Keys, tau: np.ndarray, right: bool) -> np.ndarray:
    """float64[n, 5] pose along ``keys`` at times ``tau`` (s of the nominal motion), eased."""
    times = np.array([k[0] for k in keys])
    poses = np.array([_mirror(POSES[k[1]]) if right else np.array(POSES[k[1]]) for k in keys])
    if len(keys) == 1:
        return np.repeat(poses, len(tau), axis=0)
    i = np.clip(np.searchsorted(times, tau, side="right") - 1, 0, len(times) - 2)
    u = np.clip((tau - times[i]) / (times[i + 1] - times[i]), 0.0, 1.0)
    s = (u * u * (3 - 2 * u))[:, None]
    return poses[i] * (1 - s) + poses[i + 1] * s


def arm_columns(names: tuple[str, ...]) -> list[int]:
    """Indices in ``names`` of the left then the right arm's `ARM` joints."""
    idx = {j: k for k, j in enumerate(names)}
    return [idx[side + j] for side in ("L", "R") for j in ARM]


def arm_targets(names: tuple[str, ...], t: np.ndarray, moves: tuple[ArmMove, ...], base: np.ndarray) -> np.ndarray:
    """Servo targets float64[n, J]: ``base`` (the rest posture with its wander and offsets) with
    the arm joints driven through each move's keyframes; between moves the arms ease back to rest
    (over 1.5 s) and hold it."""
    out = base.copy()
    cols = arm_columns(names)
    rest = np.concatenate([np.array(POSES["rest"]), _mirror(POSES["rest"])])
    delta = np.zeros((len(t), len(cols)))
    for k, m in enumerate(moves):
        start = m.t_s + m.latency_s
        end = moves[k + 1].t_s if k + 1 < len(moves) else t[-1] + 1.0
        live = (t >= m.t_s) & (t < end)
        if not live.any():
            continue
        tau = np.clip((t[live] - start) * m.speed, 0.0, None)
        left, right = MOTIONS[m.motion]
        pose = np.concatenate([_track(left, tau, False), _track(right, tau, True)], axis=1)
        hold_until = m.t_s + MOTION_S  # the annotation's end: ease back to rest from there
        back = np.clip((t[live] - hold_until) / 1.5, 0.0, 1.0)[:, None]
        back = back * back * (3 - 2 * back)
        off = np.asarray(m.offset)[None, :] * np.clip((t[live] - m.t_s) / 0.5, 0.0, 1.0)[:, None]
        delta[live] = (pose + off) * (1 - back) + rest[None, :] * back - rest[None, :]
    out[:, cols] += delta
    return out


def build_arm_moves(
    rng: np.random.Generator, *, rounds: int = ROUNDS, start_s: float = REST_S
) -> tuple[tuple[ArmMove, ...], float]:
    """``rounds`` rounds of all `MOTIONS` in random order from ``start_s``; the moves and the end (s)."""
    names = list(MOTIONS)
    moves, t = [], start_s
    for _ in range(rounds):
        for i in rng.permutation(len(names)):
            moves.append(
                ArmMove(
                    t,
                    names[int(i)],
                    float(rng.uniform(*LATENCY_S)),
                    float(rng.uniform(*SPEED)),
                    tuple(float(x) for x in rng.normal(0.0, POSTURE_SD, 2 * len(ARM))),
                )
            )
            t += MOTION_S + REST_S
    return tuple(moves), t
