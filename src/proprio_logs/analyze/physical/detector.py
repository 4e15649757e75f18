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


def change_point(z: np.ndarray, a: int, t: int) -> int:
    """The step in ``a..t`` after which ``z`` [n] changed: the generalised likelihood ratio's
    estimate under the better fitting of two alternatives, a step of unknown size (a push, an
    impact) and a ramp of unknown slope (a pull that builds up), each from ``tau`` on: the
    argmax over ``tau`` of the squared projection of ``z[tau..t]`` on the shape, over the shape's
    squared norm (positive projections only). A CUSUM run may leave zero on a small bias well
    before the change; a large change after it dominates these statistics wherever the run began."""
    seg = np.nan_to_num(z[a : t + 1]).astype(np.float64)
    m = len(seg)
    if m <= 1:
        return a
    i = np.arange(m, dtype=np.float64)
    suf = np.cumsum(seg[::-1])[::-1]  # sum of z[tau..t]
    suf_i = np.cumsum((seg * i)[::-1])[::-1]  # sum of z * index over tau..t
    n = m - i  # steps from tau to t
    step = np.where(suf > 0, suf**2 / n, -1.0)
    proj = suf_i - i * suf  # sum of z[j] * (j - tau)
    norm = (n - 1) * n * (2 * n - 1) / 6.0  # sum of (j - tau)^2
    ramp = np.where((proj > 0) & (norm > 0), proj**2 / np.maximum(norm, 1e-12), -1.0)
    best = step if step.max() >= ramp.max() else ramp
    return a + int(np.argmax(best))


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


def episodes(z: np.ndarray, k: float, h: np.ndarray, reach: int) -> list[Episode]:
    """Every channel's and sign's episodes of ``z`` [n, C] whose peak exceeds its channel's ``h``
    [C]. The onset is the run's start (where the evidence began to accumulate), unless the
    change point (`change_point`, sought up to ``reach`` steps after the alarm) lies more than
    ``reach`` steps later: then the run left zero on a small bias, and the change came later."""
    out = []
    for c in range(z.shape[1]):
        for sign in (1, -1):
            x = sign * z[:, c]
            s, _ = cusum(x, k)
            for a, b, p in peaks(x, k):
                if p > h[c]:
                    alarm = a + int(np.argmax(s[a : b + 1] > h[c]))
                    glr = change_point(x, a, min(b, alarm + reach))
                    out.append(Episode(c, sign, a, b, p, a if glr - a <= reach else glr, alarm))
    return sorted(out, key=lambda e: e.start)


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
    return Calibration(
        max(h, float(p[0])), rate_per_h, hours, float(a), float(b), (float(hs[0]), float(hs[-1])), int(ok.sum())
    )
