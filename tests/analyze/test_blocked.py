"""A base blocked by an obstacle whose wheels keep turning (little traction: they slip on the
spot) is a stalled base: found from the abrupt loss of wheel speed under one command, which no
commanded slow-down has, and never on a commanded ramp."""

from __future__ import annotations

import numpy as np

from proprio_logs.analyze.physical import BLOCK_FRACTION, BaseMotion, blocked_base


def _motion(speed: np.ndarray) -> BaseMotion:
    n = len(speed)
    t = np.arange(n, dtype=np.int64) * 100_000_000
    body = np.column_stack([speed / 60.0, np.zeros(n), np.zeros(n)])
    return BaseMotion(t, speed, 0.3, np.zeros((n, 3)), body, np.zeros((3, 3)))


def test_abrupt_loss_of_wheel_speed_under_one_command_is_blocked() -> None:
    ramp = np.linspace(0.0, 6.0, 12)  # 1.2 s up to cruise: a commanded start
    speed = np.concatenate([np.zeros(10), ramp, np.full(30, 6.0), np.full(40, 3.2), np.zeros(10)])
    cmd = ("standing",) * 10 + ("forward",) * 82 + ("standing",) * 10
    labels = np.array(["standing"] * 10 + ["forward"] * 82 + ["standing"] * 10, dtype=object)
    out = blocked_base(labels, _motion(speed), cmd, standing="standing")
    hit = np.flatnonzero(out != labels)
    assert hit[0] == 52 and hit[-1] == 91 and (out[hit] == "standing").all()  # from the drop to the command's end
    assert 3.2 < BLOCK_FRACTION * 6.0


def test_commanded_ramps_and_other_labels_are_left_alone() -> None:
    down = np.linspace(6.0, 0.0, 12)  # a commanded stop: 1.2 s from cruise to rest
    speed = np.concatenate([np.full(20, 6.0), down, np.zeros(10), np.full(20, 6.0), np.full(20, 1.0)])
    n = len(speed)
    cmd = ("forward",) * 20 + ("standing",) * 22 + ("rotate_cw",) * 40
    labels = np.array(["forward"] * 20 + ["standing"] * 22 + ["rotate_cw"] * 20 + ["backward"] * 20, dtype=object)
    assert n == len(cmd) == len(labels)
    out = blocked_base(labels, _motion(speed), cmd, standing="standing")
    assert (out == labels).all()  # the stop follows a command; the drop under rotate_cw is labelled otherwise
    slow = np.concatenate([np.full(20, 6.0), np.linspace(6.0, 2.0, 10), np.full(20, 2.0)])  # 1 s to a third
    out = blocked_base(np.array(["forward"] * 50, dtype=object), _motion(slow), ("forward",) * 50, standing="standing")
    assert (out == "forward").all()
