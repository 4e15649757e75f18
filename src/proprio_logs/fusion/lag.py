"""Command-to-motion lag: how long after an annotation change the body starts to move.

Motion energy per grid interval is the mean over attributes of the squared first difference,
each attribute divided by the standard deviation of its differences over the recording (so
joints, currents and IMU weigh alike). For each label change at ``c`` with a quiet enough
baseline (median energy over ``[c - baseline_s, c)``), the onset is the first time in
``[c, c + window_s]`` at which the energy's deviation from the baseline reaches half its maximum
there, interpolated linearly between grid intervals (placed at their midpoints). The lag is
the median of ``onset - c`` over changes.
"""

from __future__ import annotations

import warnings

import numpy as np

from proprio_logs.fusion.labels import change_times
from proprio_logs.types import Annotations


def motion_energy(t_ns: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(int64[n-1] interval midpoints, float64[n-1] energy; NaN where no attribute had data)."""
    if len(t_ns) < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    dx = np.diff(x, axis=0)
    whole = bool(np.isfinite(dx).all())  # the usual case: the same numbers without the NaN masks' copies
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", RuntimeWarning
        )  # all-NaN columns (an unfilled IMU field) give NaN, said elsewhere
        if whole:
            sd = np.std(dx, axis=0)
        else:
            sd = np.nanstd(dx, axis=0) if np.isfinite(dx).any() else np.zeros(dx.shape[1])
    keep = np.isfinite(sd) & (sd > 0)
    mid = t_ns[:-1] + (t_ns[1:] - t_ns[:-1]) // 2
    if not keep.any():
        return mid, np.full(len(mid), np.nan)
    z = dx[:, keep] if not keep.all() else dx
    z /= sd[keep]
    z *= z
    if whole:
        return mid, z.sum(axis=1) / z.shape[1]
    fin = np.isfinite(z)
    cnt = fin.sum(axis=1)
    e = np.where(cnt > 0, np.where(fin, z, 0.0).sum(axis=1) / np.maximum(cnt, 1), np.nan)
    return mid, e


def estimate_lag(
    t_ns: np.ndarray,
    x: np.ndarray,
    annotations: Annotations,
    *,
    baseline_s: float = 1.0,
    window_s: float = 1.5,
) -> float | None:
    """Median command-to-motion lag in seconds, or None when no change shows a clear onset.

    ``t_ns`` int64[n] grid times, ``x`` float64[n, d] fused attributes.
    """
    mid, e = motion_energy(t_ns, x)
    if len(mid) < 3:
        return None
    lags: list[float] = []
    b_ns, w_ns = int(baseline_s * 1e9), int(window_s * 1e9)
    changes = change_times(annotations)
    b0 = np.searchsorted(mid, changes - b_ns, side="left")
    c0 = np.searchsorted(mid, changes, side="left")
    w1 = np.searchsorted(mid, changes + w_ns, side="right")
    for c, lo, mi, hi in zip(changes.tolist(), b0.tolist(), c0.tolist(), w1.tolist()):
        base = e[lo:mi]
        base = base[np.isfinite(base)]
        sel = np.arange(mi, hi)
        if len(base) < 3 or len(sel) < 2:
            continue
        level = float(np.median(base))
        spread = float(np.median(np.abs(base - level)))
        dev = np.abs(e[sel] - level)
        if not np.isfinite(dev).all():
            continue
        peak = float(dev.max())
        if peak <= max(6.0 * spread, 1e-12):
            continue
        half = 0.5 * peak
        k = int(np.argmax(dev >= half))
        if k == 0:
            onset = float(mid[sel[0]])
        else:
            t_a, t_b = float(mid[sel[k - 1]]), float(mid[sel[k]])
            d_a, d_b = float(dev[k - 1]), float(dev[k])
            onset = t_a + (half - d_a) / (d_b - d_a) * (t_b - t_a)
        lags.append(max(0.0, (onset - c) / 1e9))
    return float(np.median(lags)) if lags else None
