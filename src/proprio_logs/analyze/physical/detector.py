"""A sequential change detector on normalised residuals, its threshold set by a false-alarm rate.

Per channel and sign, Page's CUSUM ``S_t = max(0, S_{t-1} + z_t - k)``, computed without a loop
(the Lindley recursion's closed form: ``X - min(0, running min X)``, ``X`` the cumulative sum).
An episode is a run of ``S > 0`` whose peak passes the threshold ``h``; the change happened at
its last zero before the peak (the onset, the maximum-likelihood change point) and ended at the
peak. ``h`` comes from clean held-out recordings (`calibrate`): the rate of episodes above a
threshold falls exponentially with it, so the rate is measured where clean recordings have
enough episodes to count and the log-linear fit is read at the target rate (1 per 10 h).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Episode:
    """One channel's change: steps ``start`` (the CUSUM run's start) to ``end`` (the statistic's
    peak), inclusive; ``onset``: where the change began (see `episodes`)."""

    channel: int
    sign: int
    start: int
    end: int
    peak: float
    onset: int
    alarm: int
    """The step the statistic first passed the threshold."""


def cusum(z: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """``(S, start)`` of the one-sided CUSUM of ``z`` [n] (NaN: no evidence, ``-k``): the
    statistic and, per step, the step after its last zero (the current run's onset)."""
    y = np.where(np.isfinite(z), z, 0.0) - k
    x = np.cumsum(y)
    low = np.minimum.accumulate(np.minimum(x, 0.0))
    s = x - low
    idx = np.arange(len(z))
    at_low = s <= 0.0
    start = np.maximum.accumulate(np.where(at_low, idx, -1)) + 1
    return s, start


def change_point(z: np.ndarray, a: int, t: int, ramps: tuple[int, ...]) -> int:
    """The step in ``a..t`` at which ``z`` [n] began to change: the generalised likelihood
    ratio's estimate over shapes that rise linearly from 0 at ``tau`` to an unknown level over
    one of ``ramps`` steps and stay there (1 step: a jump, an impact; more: a push or a pull that
    builds up): the argmax over ``tau`` and the ramp of the squared projection of ``z[tau..t]``
    on the shape over the shape's squared norm (positive projections only). Unlike a CUSUM run's
    start, which leaves zero only once the change exceeds the reference value, this places a
    slow build-up's start where it began."""
    seg = np.nan_to_num(z[a : t + 1]).astype(np.float64)
    m = len(seg)
    if m <= 1:
        return a
    j = np.arange(m, dtype=np.float64)
    s0 = np.concatenate([[0.0], np.cumsum(seg)])
    s1 = np.concatenate([[0.0], np.cumsum(seg * j)])
    tau = np.arange(m)
    best, where = -1.0, 0
    for ramp in ramps:
        end = np.minimum(tau + ramp, m)
        rising = ((s1[end] - s1[tau]) - tau * (s0[end] - s0[tau])) / ramp  # sum z_j (j - tau) / ramp
        proj = rising + (s0[m] - s0[end])  # plus the plateau
        n_rise = end - tau
        norm = (n_rise - 1) * n_rise * (2 * n_rise - 1) / (6.0 * ramp**2) + (m - end)
        stat = np.where((proj > 0) & (norm > 0), proj**2 / np.maximum(norm, 1e-12), -1.0)
        i = int(np.argmax(stat))
        if stat[i] > best:
            best, where = float(stat[i]), i
    return a + where


def peaks(z: np.ndarray, k: float) -> list[tuple[int, int, float]]:
    """``(start, end, peak)`` of every run of ``S > 0`` of the CUSUM of ``z`` [n]."""
    s, start = cusum(z, k)
    pos = s > 0
    if not pos.any():
        return []
    edges = np.diff(np.concatenate([[0], pos.astype(np.int8), [0]]))
    lo, hi = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    top = np.maximum.reduceat(s, lo)
    out = []
    for a, b, p in zip(lo.tolist(), hi.tolist(), top.tolist()):
        i = a + int(np.argmax(s[a:b]))
        out.append((int(start[i]), i, float(p)))
    return out


def episodes(
    z: np.ndarray, k: float, h: np.ndarray, reach: int, ramps: tuple[int, ...], lookback: int
) -> list[Episode]:
    """Every channel's and sign's episodes of ``z`` [n, C] whose peak exceeds its channel's ``h``
    [C]. The onset is the change point (`change_point` with ``ramps``) from ``lookback`` steps
    before the run's start (a build-up begins under the reference value) to ``reach`` steps after
    the alarm (the change's level shows after it). The episode ends at the statistic's peak
    before it falls by ``h`` (`alarms`)."""
    out = []
    for c in range(z.shape[1]):
        for sign in (1, -1):
            x = sign * z[:, c]
            for a, b, p, alarm in alarms(x, k, float(h[c])):
                onset = change_point(x, max(0, a - lookback), min(b, alarm + reach), ramps)
                out.append(Episode(c, sign, a, b, p, onset, alarm))
    return sorted(out, key=lambda e: e.start)


def alarms(x: np.ndarray, k: float, h: float) -> list[tuple[int, int, float, int]]:
    """``(start, peak step, peak, alarm step)`` of each change of ``x`` [n] the CUSUM passes ``h``
    on. A change ends at the statistic's peak before it falls by ``h`` from it (or to 0), and the
    CUSUM restarts after it: it would otherwise take peak / k steps to forget a long change, and
    join the next one to it (two skipped commands a minute apart)."""
    out = []
    pos, n = 0, len(x)
    while pos < n:
        s, start = cusum(x[pos:], k)
        over = s > h
        if not over.any():
            break
        i = int(np.argmax(over))
        seg = s[i:]
        dropped = np.flatnonzero((np.maximum.accumulate(seg) - seg > h) | (seg <= 0))
        j = int(dropped[0]) if len(dropped) else len(seg)
        top = i + int(np.argmax(seg[:j]))
        out.append((pos + int(start[top]), pos + top, float(s[top]), pos + i))
        pos += top + 1
    return out


def merged(eps: list[Episode], gap: int) -> list[list[Episode]]:
    """Episodes grouped into deviations: overlapping or closer than ``gap`` steps."""
    groups: list[list[Episode]] = []
    end = -(10**12)
    for e in sorted(eps, key=lambda e: e.start):
        if groups and e.start <= end + gap:
            groups[-1].append(e)
            end = max(end, e.end)
        else:
            groups.append([e])
            end = e.end
    return groups


def peak_values(z: np.ndarray, k: float) -> np.ndarray:
    """float64[m]: the peak of every CUSUM run of every channel and sign of ``z`` [n, C]."""
    return np.array([p for c in range(z.shape[1]) for sign in (1, -1) for _, _, p in peaks(sign * z[:, c], k)])


@dataclass(frozen=True)
class Calibration:
    """``threshold`` for ``rate_per_h`` from ``hours`` of clean recordings: ``log rate(h) = a - b h``
    fitted on the thresholds ``fit_range`` where the clean peaks were counted."""

    threshold: float
    rate_per_h: float
    hours: float
    a: float
    b: float
    fit_range: tuple[float, float]
    peaks_counted: int

    def rate(self, h: float) -> float:
        """Episodes per hour the fit expects above ``h``."""
        return float(np.exp(self.a - self.b * h))

    def as_dict(self) -> dict:
        return {
            "rate_per_h": self.rate_per_h,
            "hours": round(self.hours, 3),
            "a": round(self.a, 4),
            "b": round(self.b, 4),
            "fit_range": [round(x, 2) for x in self.fit_range],
            "peaks_counted": self.peaks_counted,
        }


def calibrate(peak_sets: list[np.ndarray], hours: float, rate_per_h: float, *, least: int = 5) -> Calibration:
    """The threshold whose episodes (peaks of `peak_values` over clean recordings totalling
    ``hours``) come at ``rate_per_h``: the exponential tail fitted to the peaks' counts from the
    threshold where ``least`` * 20 peaks exceed it up to where ``least`` do (more counts would be
    the bulk, not the tail; fewer, noise), read at the target rate."""
    p = np.sort(np.concatenate([np.asarray(x, dtype=np.float64) for x in peak_sets]))[::-1]
    if len(p) < least * 4 or hours <= 0:
        raise ValueError(f"calibration needs at least {least * 4} clean CUSUM runs, got {len(p)}")
    n_hi = min(len(p), least * 20)
    hs = np.linspace(p[n_hi - 1], p[least - 1], 12)
    counts = np.array([(p > h).sum() for h in hs], dtype=np.float64)
    ok = counts >= 1
    b, a = np.polyfit(hs[ok], np.log(counts[ok] / hours), 1)
    b = -b
    if b <= 0:
        raise ValueError("the clean peaks' tail does not fall with the threshold")
    h = float((a - np.log(rate_per_h)) / b)
    return Calibration(h, rate_per_h, hours, float(a), float(b), (float(hs[0]), float(hs[-1])), int(ok.sum()))
