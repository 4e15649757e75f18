"""The equidistant grid and batch linear interpolation onto it (the method's step 2).

Grid: ``t_i = t0 + rint(i * 1e9 / rate_hz)`` nanoseconds. ``t0`` is anchored deterministically:
the first whole multiple (counted from the Unix epoch) of the grid period rounded to whole
nanoseconds that is at or after the latest first reading of any sensor, so every sensor has a
reading at or before ``t0``. The grid keeps ``t_i`` strictly before every sensor's last reading
(each needs a reading after ``t_i`` to bracket it): nothing is extrapolated.

Value of a sensor at ``t_i``, with ``t_prev <= t_i < t_new`` its bracketing readings:
``(r_prev * (t_new - t_i) + r_new * (t_i - t_prev)) / (t_new - t_prev)``, computed in float64
from exact int64 differences, or NaN when ``t_new - t_prev > max_gap_ns`` (a gap).
`proprio_logs.fusion.streaming` uses the very same arithmetic.

A sensor with ``resample = "mean"`` gets instead the mean of its readings in each grid step,
those with ``t_i - W < t <= t_i`` (``W = rint(1e9 / rate_hz)``), summed in time order from
zero in float64 and divided by their count; a step with no reading falls back to the
interpolation above. Gaps are the same in both modes. The streaming path sums in the same order.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from proprio_logs.errors import FusionError
from proprio_logs.limits import MAX_GRID_ROWS, MAX_RATE_HZ, MIN_RATE_HZ, in_range, short_repr


def grid_step_ns(rate_hz: float) -> float:
    """The grid period in (fractional) nanoseconds."""
    return 1e9 / rate_hz


def check_rate(rate_hz: float) -> None:
    """`FusionError` (``param`` ``rate_hz``) for a grid rate outside `MIN_RATE_HZ` ..
    `MAX_RATE_HZ` (NaN and infinities included): a grid faster than the fastest stream invents
    data, and the extremes overflow the nanosecond clock."""
    if not in_range(rate_hz, MIN_RATE_HZ, MAX_RATE_HZ):
        raise FusionError(
            f"rate_hz must be a grid rate from {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz (the fastest proprioceptive "
            f"streams are ~1 kHz; a faster grid invents data), got {short_repr(rate_hz)}.",
            param="rate_hz",
        )


def anchor_t0(first_ns: Iterable[int], rate_hz: float) -> int:
    """The grid start: first multiple of ``rint(1e9 / rate_hz)`` ns at or after ``max(first_ns)``
    (`check_rate` first)."""
    check_rate(rate_hz)
    latest = max(int(t) for t in first_ns)
    period = max(1, int(round(grid_step_ns(rate_hz))))
    return -(-latest // period) * period


def grid_time(t0_ns: int, i: int, rate_hz: float) -> int:
    """``t_i`` for one index (the scalar twin of `grid_times`)."""
    return t0_ns + round(float(i) * grid_step_ns(rate_hz))  # round half to even, like np.rint


def grid_times(t0_ns: int, end_ns: int, rate_hz: float) -> np.ndarray:
    """int64[n]: every ``t_i >= t0_ns`` with ``t_i < end_ns``; `FusionError` for a rate out of
    bounds (`check_rate`) or more than `MAX_GRID_ROWS` rows, before anything is allocated."""
    check_rate(rate_hz)
    if end_ns <= t0_ns:
        return np.zeros(0, dtype=np.int64)
    step = grid_step_ns(rate_hz)
    n = int((end_ns - t0_ns) / step) + 2
    if n > MAX_GRID_ROWS + 2:
        raise FusionError(
            f"rate_hz {rate_hz:g} Hz over {(end_ns - t0_ns) / 1e9:,.1f} s makes a grid of {n - 2:,} rows "
            f"(at most {MAX_GRID_ROWS:,}); fuse at a lower rate or a shorter part of the recording.",
            param="rate_hz",
        )
    t = t0_ns + np.rint(np.arange(n, dtype=np.int64) * step).astype(np.int64)
    return t[t < end_ns]


def interpolate_values(
    t_prev: np.ndarray, t_new: np.ndarray, t_i: np.ndarray, r_prev: np.ndarray, r_new: np.ndarray
) -> np.ndarray:
    """The method's equation, vectorised: rows [n, d] at ``t_i`` from brackets (int64 times)."""
    a = (t_new - t_i).astype(np.float64)
    b = (t_i - t_prev).astype(np.float64)
    d = (t_new - t_prev).astype(np.float64)
    return (r_prev * a[:, None] + r_new * b[:, None]) / d[:, None]


@dataclass(frozen=True)
class Gap:
    """Readings of ``sensor`` at ``start_ns`` and ``end_ns`` further apart than ``max_gap_ns``;
    ``rows`` grid rows fall between them (invalid)."""

    sensor: str
    start_ns: int
    end_ns: int
    max_gap_ns: float
    rows: int

    def message(self, origin_ns: int) -> str:
        return (
            f"Sensor {self.sensor!r}: no reading for {(self.end_ns - self.start_ns) / 1e9:.3f} s from "
            f"{(self.start_ns - origin_ns) / 1e9:.3f} s to {(self.end_ns - origin_ns) / 1e9:.3f} s "
            f"(limit {self.max_gap_ns / 1e9:.3f} s): {self.rows} grid row(s) invalid."
        )


def gap_warnings(gaps: list[Gap], origin_ns: int, *, limit: int = 10) -> list[str]:
    """One sentence per gap (sensor order, then time), at most ``limit`` per sensor, then a summary."""
    out: list[str] = []
    by_sensor: dict[str, list[Gap]] = {}
    for g in gaps:
        by_sensor.setdefault(g.sensor, []).append(g)
    for name, gs in by_sensor.items():
        out += [g.message(origin_ns) for g in gs[:limit]]
        if len(gs) > limit:
            rest = gs[limit:]
            out.append(f"Sensor {name!r}: {len(rest)} more gap(s) ({sum(g.rows for g in rest)} grid row(s) invalid).")
    return out


def bin_width_ns(rate_hz: float) -> int:
    """``W``: the width of a grid step's bin for ``resample = "mean"`` (whole nanoseconds)."""
    return max(1, int(round(grid_step_ns(rate_hz))))


def bin_means(t_ns: np.ndarray, values: np.ndarray, grid: np.ndarray, width_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """``(means float64[len(grid), d], counts int64[len(grid)])`` of the readings with
    ``t_i - width_ns < t <= t_i``: summed in time order from zero (one vectorised pass per
    reading position, so the sums are the streaming path's bit for bit); NaN rows where none."""
    lo = np.searchsorted(t_ns, grid - width_ns, side="right")
    count = np.searchsorted(t_ns, grid, side="right") - lo
    sums = np.zeros((len(grid), values.shape[1]), dtype=np.float64)
    for k in range(int(count.max()) if len(count) else 0):
        rows = np.flatnonzero(count > k)
        sums[rows] += values[lo[rows] + k]
    with np.errstate(invalid="ignore", divide="ignore"):
        return sums / count[:, None], count


def resample(
    name: str,
    t_ns: np.ndarray,
    values: np.ndarray,
    grid: np.ndarray,
    max_gap_ns: float,
    *,
    mode: str = "interp",
    width_ns: int | None = None,
) -> tuple[np.ndarray, list[Gap]]:
    """float64[len(grid), d] of one preprocessed stream on the grid, and its gaps.

    ``grid`` must lie in ``[t_ns[0], t_ns[-1])`` (what `grid_times` gives); rows whose
    bracketing readings are further apart than ``max_gap_ns`` are NaN. ``mode`` "mean": the
    mean of the readings in each step's bin of ``width_ns`` (`bin_means`), interpolation where
    a bin is empty.
    """
    j = np.searchsorted(t_ns, grid, side="right") - 1
    tp, tn = t_ns[j], t_ns[j + 1]
    out = interpolate_values(tp, tn, grid, values[j], values[j + 1])
    if mode == "mean":
        if width_ns is None:
            raise ValueError("resample(mode='mean') needs width_ns")
        means, count = bin_means(t_ns, values, grid, width_ns)
        out[count > 0] = means[count > 0]
    in_gap = (tn - tp) > max_gap_ns
    out[in_gap] = np.nan
    gaps: list[Gap] = []
    if in_gap.any():
        gj, counts = np.unique(j[in_gap], return_counts=True)
        gaps = [Gap(name, int(t_ns[k]), int(t_ns[k + 1]), max_gap_ns, int(c)) for k, c in zip(gj, counts)]
    return out, gaps
