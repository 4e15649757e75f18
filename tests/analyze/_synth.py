"""Synthetic Predictions from run-length label sequences (10 Hz grid), for analyze tests."""

from __future__ import annotations

import numpy as np

from proprio_logs.types import Predictions

CLASSES = ("standing", "forward", "backward", "left", "right", "rotate_cw", "rotate_ccw")
RATE = 10.0
T0 = 1_700_000_000_000_000_000


def steps(runs: list[tuple[str, float]]) -> list[str]:
    """Expand ``[(label, seconds), ...]`` into one label per 0.1 s step."""
    out: list[str] = []
    for label, seconds in runs:
        out += [label] * int(round(seconds * RATE))
    return out


def make_predictions(
    commanded: list[tuple[str, float]],
    predicted: list[tuple[str, float]],
    *,
    confidence: float = 0.9,
    invalid: tuple[int, ...] = (),
) -> Predictions:
    cmd = steps(commanded)
    pr = steps(predicted)
    assert len(cmd) == len(pr), (len(cmd), len(pr))
    n = len(cmd)
    t = T0 + (np.arange(n, dtype=np.int64) * int(1e9 / RATE))
    proba = np.full((n, len(CLASSES)), (1 - confidence) / (len(CLASSES) - 1), dtype=np.float32)
    proba[np.arange(n), [CLASSES.index(p) for p in pr]] = confidence
    valid = np.ones(n, dtype=bool)
    for i in invalid:
        valid[i] = False
        proba[i] = np.nan
    return Predictions(t_ns=t, classes=CLASSES, proba=proba, valid=valid, commanded=tuple(cmd), model="synthetic")


def at(seconds: float) -> int:
    return T0 + int(round(seconds * RATE)) * int(1e9 / RATE)
