"""Per-step summaries of a fast stream, so that a slow grid keeps what lies above its Nyquist.

A 100 Hz accelerometer on a 10 Hz grid loses everything above 5 Hz to interpolation or a bin
mean, and on a robot's terrain runs most of the class lives there (vibration). A sensor whose
profile declares a ``summary`` therefore gets, for each of its attributes ``a`` and each grid
step ``t_i``, statistics of its preprocessed readings in ``(t_i - W, t_i]``:

* ``a_rms``, ``a_std``, ``a_range``: root mean square, standard deviation, max - min;
* ``a_band{k}``: log10 of the mean periodogram power (mean removed, Hann window) of the bins
  whose frequency lies in ``[edges[k], edges[k+1])`` Hz; a band that holds no bin (narrower
  than the window's resolution, or above its Nyquist) takes the bin nearest to its centre.

The frequencies come from the window's own readings (their count and time span), so every
number is a function of the readings in the window alone: anti-aliased by construction (no
decimation), and the streaming synchroniser gets the same numbers bit for bit by calling
`summarise` on the same window. A window holding fewer than `MIN_READINGS` readings, or under
half of those its nominal period promises (a gap), gives NaN: the step is invalid.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from proprio_logs.profiles.model import Summary

STATS = ("rms", "std", "range")
"""The statistics a summary may name, in their column order."""
MIN_READINGS = 4
"""Fewest readings a window needs for a spectrum (two positive-frequency bins) and the stats."""
CHUNK_VALUES = 2_000_000
"""Readings x columns gathered at once (16 MB of float64; the spectrum needs a few times that)."""
POWER_FLOOR = 1e-12
"""Added to a band's power before the log: a flat (constant) window gives log10 of this."""


def summary_names(attributes: Sequence[str], stats: Sequence[str], edges_hz: Sequence[float]) -> tuple[str, ...]:
    """The summary columns of ``attributes``, attribute by attribute: stats, then bands."""
    bands = [f"band{k}" for k in range(len(edges_hz) - 1)]
    return tuple(f"{a}_{s}" for a in attributes for s in (*stats, *bands))


def summarise(t_ns: np.ndarray, x: np.ndarray, stats: Sequence[str], edges_hz: Sequence[float]) -> np.ndarray:
    """float64[r, d * (len(stats) + bands)] from ``r`` windows of ``c`` readings each.

    ``t_ns`` int64[r, c] and ``x`` float64[r, c, d], readings in time order. Every reduction
    runs along a contiguous last axis, row by row, so one window gives the same bits alone as
    among many.
    """
    r, c, d = x.shape
    xs = np.ascontiguousarray(x.transpose(0, 2, 1))  # [r, d, c]
    cols: list[np.ndarray] = []
    for s in stats:
        if s == "rms":
            cols.append(np.sqrt(np.mean(xs * xs, axis=2)))
        elif s == "std":
            cols.append(np.std(xs, axis=2))
        elif s == "range":
            cols.append(np.max(xs, axis=2) - np.min(xs, axis=2))
        else:
            raise ValueError(f"unknown summary statistic {s!r}; expected one of {STATS}")
    if len(edges_hz) > 1:
        cols += list(_log_bands(t_ns, xs, edges_hz).transpose(2, 0, 1))
    if not cols:
        return np.zeros((r, 0))
    return np.stack(cols, axis=2).reshape(r, -1)


def _log_bands(t_ns: np.ndarray, xs: np.ndarray, edges_hz: Sequence[float]) -> np.ndarray:
    """float64[r, d, bands]: log10 mean periodogram power per band of windows ``xs`` [r, d, c]."""
    r, d, c = xs.shape
    w = np.hanning(c + 2)[1:-1]  # no zero end points: every reading counts
    spec = np.fft.rfft((xs - np.mean(xs, axis=2, keepdims=True)) * w, axis=2)
    p = ((spec.real**2 + spec.imag**2) / float(np.sum(w * w)))[:, :, 1:]  # positive frequencies
    span = (t_ns[:, -1] - t_ns[:, 0]).astype(np.float64)
    fs = (c - 1) * 1e9 / np.where(span > 0, span, np.nan)  # [r]: the window's own rate
    freq = fs[:, None] * np.arange(1, p.shape[2] + 1)[None, :] / c  # [r, K]
    out = np.empty((r, d, len(edges_hz) - 1))
    for b in range(len(edges_hz) - 1):
        lo, hi = float(edges_hz[b]), float(edges_hz[b + 1])
        inside = (freq >= lo) & (freq < hi)
        n_in = inside.sum(axis=1)
        mean_in = np.sum(p * inside[:, None, :], axis=2) / np.maximum(n_in, 1)[:, None]
        centre = np.sqrt(lo * hi) if lo > 0 else hi / 2
        nearest = np.argmin(np.abs(np.nan_to_num(freq, nan=np.inf) - centre), axis=1)
        out[:, :, b] = np.where((n_in > 0)[:, None], mean_in, p[np.arange(r), :, nearest])
    out[~np.isfinite(fs)] = np.nan
    return np.log10(out + POWER_FLOOR)


def needed_readings(window_ns: int, period_ns: float) -> int:
    """Fewest readings a window must hold: `MIN_READINGS`, or half of what the period promises."""
    return max(MIN_READINGS, int(0.5 * window_ns / period_ns)) if period_ns > 0 else MIN_READINGS


def summaries_on_grid(
    t_ns: np.ndarray,
    values: np.ndarray,
    grid: np.ndarray,
    window_ns: int,
    period_ns: float,
    stats: Sequence[str],
    edges_hz: Sequence[float],
) -> np.ndarray:
    """float64[len(grid), d * (len(stats) + bands)]: each grid step's window summarised.

    Windows are grouped by their reading count and summarised a group (of at most
    `CHUNK_VALUES` values) at a time: a jittery stream has a few distinct counts. Rows too
    short (`needed_readings`) are NaN.
    """
    d = values.shape[1]
    width = d * (len(stats) + max(len(edges_hz) - 1, 0))
    out = np.full((len(grid), width), np.nan)
    lo = np.searchsorted(t_ns, grid - window_ns, side="right")
    count = np.searchsorted(t_ns, grid, side="right") - lo
    need = needed_readings(window_ns, period_ns)
    for c in np.unique(count[count >= need]).tolist():
        rows = np.flatnonzero(count == c)
        step = max(1, CHUNK_VALUES // (c * max(d, 1)))
        for k in range(0, len(rows), step):
            part = rows[k : k + step]
            idx = lo[part, None] + np.arange(c)[None, :]
            out[part] = summarise(t_ns[idx], values[idx], stats, edges_hz)
    return out


def window_ns(summary: Summary) -> int:
    """The summary's window in whole nanoseconds."""
    return max(1, int(round(summary.window_s * 1e9)))


def sensor_summaries(
    summary: Summary, t_ns: np.ndarray, values: np.ndarray, grid: np.ndarray, period_ns: float, on_grid: np.ndarray
) -> np.ndarray:
    """One sensor's summary columns on the grid; NaN wherever its values on the grid
    (``on_grid``) are (a gap), as the streaming path emits them."""
    out = summaries_on_grid(t_ns, values, grid, window_ns(summary), period_ns, summary.stats, summary.bands_hz)
    out[~np.isfinite(on_grid).all(axis=1)] = np.nan
    return out
