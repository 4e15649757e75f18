"""Training data from fused frames: windows of valid rows, by-recording splits, the scaler.

Splits are by recording, never by row (neighbouring rows are near copies, so a row split would
leak the test set into training); the scaler is fitted on training rows only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from proprio_logs.errors import FusionError, ModelError
from proprio_logs.types import FusedFrame

if TYPE_CHECKING:
    from sklearn.preprocessing import StandardScaler


def window_offset(window: int, mode: str) -> int:
    """Row of ``t`` inside a window: ``window - 1`` (causal, ends at t) or ``window // 2`` (centred)."""
    if mode == "causal":
        return window - 1
    if mode == "centred":
        return window // 2
    raise FusionError(f"windows: mode must be 'causal' or 'centred', got {mode!r}.")


WINDOW_STEPS = (5, 255)
"""Bounds of a window given in seconds: 5 steps at least (a TCN of 2 layers), 255 at most (kernel 3,
dilations 1 .. 64: 7 layers; 3.1 s at 200 Hz would be 621 steps, a network 10 times slower)."""


def window_steps(seconds: float, rate_hz: float) -> tuple[int, str | None]:
    """The odd number of grid steps nearest ``seconds`` at ``rate_hz`` (a centred window has t in
    its middle; the TCNs span odd windows), within `WINDOW_STEPS`, and a note when it was bounded."""
    if not (seconds > 0 and math.isfinite(seconds)):
        raise ModelError(f"window must be a positive number of seconds, got {seconds}.", param="window_s")
    exact = seconds * rate_hz
    steps = 2 * int(math.floor((exact - 1) / 2 + 0.5)) + 1
    lo, hi = WINDOW_STEPS
    bounded = min(max(steps, lo), hi)
    if bounded == steps:
        return steps, None
    return bounded, (
        f"a {seconds:g} s window is {exact:.0f} steps at {rate_hz:g} Hz; using {bounded} "
        f"({bounded / rate_hz:.2f} s, the {'fewest' if bounded == lo else 'most'} a window in seconds takes)"
    )


def first_few(names: Sequence[str], k: int = 5) -> str:
    """``a, b, c, d, e and 3 more``: a list of names short enough for an error message."""
    return ", ".join(names[:k]) + (f" and {len(names) - k} more" if len(names) > k else "")


def check_attributes(frame: FusedFrame, attributes: Sequence[str], *, reader: str = "the model") -> None:
    """`ModelError` where ``frame`` lacks any of the ``attributes`` that ``reader`` reads (the one
    check of windows, training, inference and the segment models)."""
    missing = [a for a in attributes if a not in frame.attributes]
    if missing:
        raise ModelError(
            f"Frame {frame.source or '(unnamed)'} (profile {frame.profile_name!r}) lacks the attribute(s) "
            f"{first_few(missing)} that {reader} reads; fuse the recording with the profile {reader} was made "
            f"for, or choose attributes of this one."
        )


def window_rows(
    frame: FusedFrame, attributes: Sequence[str], window: int, mode: str = "centred"
) -> tuple[np.ndarray, np.ndarray, int]:
    """What `windows` cuts, without cutting it: ``x`` float32[n, d] (``attributes`` order), the
    first rows ``starts`` int64[m] of every window whose rows are all valid, and the offset of
    ``t`` inside a window. ``sliding_window_view(x, window, axis=0)[starts]`` are the windows."""
    if window < 1:
        raise FusionError(f"windows: window must be >= 1 row, got {window}.")
    off = window_offset(window, mode)
    check_attributes(frame, attributes)
    x = frame.matrix(tuple(attributes))
    if len(x) < window:
        return x.astype(np.float32), np.zeros(0, dtype=np.int64), off
    ok = valid_rows(frame, x)
    bad = np.concatenate([[0], np.cumsum(~ok)])
    starts = np.flatnonzero((bad[window:] - bad[:-window]) == 0).astype(np.int64)
    return x.astype(np.float32), starts, off


def valid_rows(frame: FusedFrame, x: np.ndarray) -> np.ndarray:
    """bool[n]: rows a window may hold, the frame's valid ones with every value of ``x`` finite."""
    return frame.valid.astype(bool) & np.isfinite(x).all(axis=1)


def edge_rows(ok: np.ndarray, window: int) -> tuple[np.ndarray, np.ndarray]:
    """A centred window at the recording's edges: the steps within ``window // 2`` of its first and
    last valid row, ``steps`` int64[m], and the rows each one reads, ``idx`` int64[m, window]: its
    window with the rows beyond those ends replaced by the end row (edge padding, as a sensor
    that held still). Only steps whose padded window is all valid (``ok``); none where the valid
    span is shorter than one window. No step here has a whole window of its own."""
    h = window // 2
    v = np.flatnonzero(ok)
    if len(v) == 0 or v[-1] - v[0] + 1 < window:
        return np.zeros(0, np.int64), np.zeros((0, window), np.int64)
    a, b = int(v[0]), int(v[-1])
    steps = np.concatenate([np.arange(a, a + h), np.arange(b - h + 1, b + 1)]).astype(np.int64)
    idx = np.clip(steps[:, None] - h + np.arange(window)[None, :], a, b)
    keep = ok[idx].all(axis=1)
    return steps[keep], idx[keep]


def cut_windows(x: np.ndarray, starts: np.ndarray, window: int) -> np.ndarray:
    """float32[len(starts), window, d]: the windows of rows ``starts[k] ..`` of ``x``."""
    view = sliding_window_view(x, window, axis=0)  # [n-W+1, d, W], no copy
    return np.ascontiguousarray(view[starts].transpose(0, 2, 1), dtype=np.float32)


def windows(
    frame: FusedFrame, attributes: Sequence[str], window: int, mode: str = "centred"
) -> tuple[np.ndarray, np.ndarray]:
    """Every window of ``window`` consecutive rows whose rows are all valid.

    Returns ``X`` float32[m, window, d] (``attributes`` order) and ``idx`` int64[m], the row of
    ``t`` each window belongs to: causal windows are rows ``t-W+1 .. t``; centred windows rows
    ``t - W//2 .. t - W//2 + W - 1`` (W=5: ``t-2 .. t+2``). Memory: m * W * d floats; a long
    recording is better cut batch by batch (`window_rows`, `cut_windows`).
    """
    x, starts, off = window_rows(frame, attributes, window, mode)
    if len(x) < window:
        return np.zeros((0, window, x.shape[1]), dtype=np.float32), starts
    return cut_windows(x, starts, window), starts + off


def labels_at(frame: FusedFrame, idx: np.ndarray) -> np.ndarray:
    """object[m]: the commanded label of rows ``idx`` (None where unannotated)."""
    return np.asarray(frame.df["commanded"].to_list(), dtype=object)[idx]


def split_by_recording(
    frames: Sequence[FusedFrame], *, test_fraction: float = 0.3, seed: int = 0
) -> tuple[list[FusedFrame], list[FusedFrame]]:
    """(train, test): whole recordings, ``round(test_fraction * n)`` of them (at least one when
    n >= 2) drawn with ``seed``; the order within each part follows the input."""
    n = len(frames)
    if not 0 <= test_fraction < 1:
        raise FusionError(f"split_by_recording: test_fraction must be in [0, 1), got {test_fraction}.")
    k = int(round(test_fraction * n))
    if n >= 2 and test_fraction > 0:
        k = min(max(k, 1), n - 1)
    test_idx = set(np.random.default_rng(seed).permutation(n)[:k].tolist())
    return ([f for i, f in enumerate(frames) if i not in test_idx], [f for i, f in enumerate(frames) if i in test_idx])


def fit_scaler(frames: Sequence[FusedFrame], attributes: Sequence[str]) -> StandardScaler:
    """A StandardScaler fitted on the valid rows of ``frames`` (pass the training frames only)."""
    from sklearn.preprocessing import StandardScaler  # scikit-learn's import costs ~0.9 s: training only

    rows = []
    for f in frames:
        check_attributes(f, attributes)
        x = f.matrix(tuple(attributes))
        rows.append(x[f.valid.astype(bool) & np.isfinite(x).all(axis=1)])
    data = np.concatenate(rows) if rows else np.zeros((0, len(attributes)))
    if len(data) == 0:
        raise FusionError("fit_scaler: the given frames have no valid rows to fit on.")
    return StandardScaler().fit(data)
