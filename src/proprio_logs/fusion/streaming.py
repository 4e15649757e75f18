"""Online synchronisation: readings in, fused grid rows out, the same numbers as `fuse`.

`StreamingFuser` is fed one reading at a time per sensor, in arrival order (sensors interleaved
any way; each sensor's own readings in time order). It preprocesses each reading (the same
`Preprocessor` as the batch path), and when a sensor's new reading brackets grid times
``t_prev <= t_i < t_new`` it interpolates them with the method's equation (or NaN across a gap).
Row ``i`` is emitted as soon as every sensor has passed ``t_i``.

Agreement with `proprio_logs.fusion.fuse` (bit-for-bit on the shipped samples and in the
hypothesis tests) needs the same inputs: the same rate, the same nominal sensor periods
(``periods_ns``; the batch path takes them from the same argument, else the streams' median
periods: see `proprio_logs.fusion.frame.nominal_periods`) and the same ``t0`` (by default both
anchor it with `proprio_logs.fusion.grid.anchor_t0` on the sensors' first readings).

Buffers are bounded: rows wait for the slowest sensor for at most ``max_skew_s`` of grid time;
past that they are emitted invalid (NaN for the silent sensor) with a warning, so one dead
sensor cannot stall or exhaust the pipeline. Only then can the output differ from the batch path.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from proprio_logs.errors import FusionError
from proprio_logs.fusion.frame import build_frame, nominal_periods
from proprio_logs.fusion.grid import (
    Gap,
    anchor_t0,
    bin_width_ns,
    check_rate,
    gap_warnings,
    grid_step_ns,
    grid_time,
)
from proprio_logs.fusion.preprocess import Preprocessor
from proprio_logs.fusion.summaries import needed_readings, summarise, window_ns
from proprio_logs.profiles.model import Profile, Summary
from proprio_logs.types import FusedFrame, Recording


@dataclass(frozen=True)
class FusedRow:
    """One fused reading: grid index ``i``, ``t_ns``, ``values`` float64[d] (profile attribute
    order, NaN in a gap) and ``valid`` (every value present)."""

    i: int
    t_ns: int
    values: np.ndarray
    valid: bool


@dataclass
class _Sensor:
    name: str
    pre: Preprocessor
    max_gap_ns: float
    seen_t: int | None = None
    prev: tuple[int, np.ndarray] | None = None
    next_i: int = 0
    start_i: int | None = None
    pending: list[tuple[int, np.ndarray]] = field(default_factory=list)
    rows: deque[tuple[int, np.ndarray, int | None]] = field(default_factory=deque)
    gaps: dict[int, list[int]] = field(default_factory=dict)
    readings: int = 0
    dropped: int = 0
    mean: bool = False
    window: deque[tuple[int, np.ndarray]] = field(default_factory=deque)
    """With ``mean`` or a summary: the readings a coming grid step's bin or summary window
    may still hold, in time order."""
    summary: Summary | None = None
    period_ns: float = 0.0
    width: int = 0
    """Columns of the sensor's rows: its values, then its summaries."""


class StreamingFuser:
    """Fuse readings as they arrive.

    Args:
        profile: the robot profile (sensors, attributes, default rate and gap factor).
        periods_ns: nominal reading period per sensor name (ns), required: it sets each
            sensor's gap limit (``max_gap_factor * period``) and filter rate before any data.
        rate_hz: grid rate (default ``profile.rate_hz``).
        t0_ns: grid start; default: anchored on the sensors' first readings like `fuse`.
        max_gap_factor: default ``profile.max_gap_factor``.
        fields: column names of each sensor's ``values`` (default the sensor's ``raw_fields``,
            what `proprio_logs.ingest` produces).
        max_skew_s: how long rows wait for the slowest sensor (grid time) before being
            emitted invalid.
    """

    def __init__(
        self,
        profile: Profile,
        *,
        periods_ns: Mapping[str, float],
        rate_hz: float | None = None,
        t0_ns: int | None = None,
        max_gap_factor: float | None = None,
        fields: Mapping[str, Sequence[str]] | None = None,
        max_skew_s: float = 30.0,
    ) -> None:
        self.profile = profile
        self.rate_hz = float(rate_hz or profile.rate_hz)
        check_rate(self.rate_hz)
        self.max_gap_factor = float(max_gap_factor or profile.max_gap_factor)
        self.attributes = profile.attributes
        self._t0 = None if t0_ns is None else int(t0_ns)
        self._max_rows = max(1, int(max_skew_s * self.rate_hz))
        self._max_skew_ns = max_skew_s * 1e9
        self._emit_i: int | None = None
        self._forced = 0
        self._sensors: dict[str, _Sensor] = {}
        for s in profile.sensors:
            if s.name not in periods_ns:
                raise FusionError(
                    f"StreamingFuser needs the nominal period of every sensor; periods_ns lacks {s.name!r} "
                    f"(got {sorted(periods_ns)}). Pass e.g. periods_ns={{'{s.name}': 2e7}} for 50 Hz."
                )
            period = float(periods_ns[s.name])
            gap = self.max_gap_factor * period
            cols = tuple(fields[s.name]) if fields and s.name in fields else s.raw_fields
            self._sensors[s.name] = _Sensor(
                s.name,
                Preprocessor(s, cols, period_ns=period, max_gap_ns=gap),
                gap,
                mean=s.resample == "mean",
                summary=s.summary,
                period_ns=period,
                width=len(s.attributes),
            )
        self._width = bin_width_ns(self.rate_hz)

    @property
    def t0_ns(self) -> int | None:
        """The grid start (None until every sensor has sent a reading, when anchored)."""
        return self._t0

    def push(self, sensor: str, t_ns: int, values: np.ndarray) -> list[FusedRow]:
        """Feed one reading (raw ``values`` in the sensor's column order); get the rows now complete."""
        s = self._sensors.get(sensor)
        if s is None:
            raise FusionError(
                f"StreamingFuser.push: unknown sensor {sensor!r}; profile {self.profile.name!r} has "
                f"{list(self._sensors)}."
            )
        t = int(t_ns)
        if s.seen_t is not None and t <= s.seen_t:
            s.dropped += 1
            return []
        s.seen_t = t
        s.readings += 1
        r = s.pre.step(t, values)
        if self._t0 is None:
            s.pending.append((t, r))
            if all(x.pending for x in self._sensors.values()):
                self._t0 = anchor_t0((x.pending[0][0] for x in self._sensors.values()), self.rate_hz)
                for x in self._sensors.values():
                    for tt, rr in x.pending:
                        self._fill(x, tt, rr)
                    x.pending = []
            else:
                firsts = [x.pending[0][0] for x in self._sensors.values() if x.pending]
                if t - min(firsts) > self._max_skew_ns:
                    silent = [x.name for x in self._sensors.values() if not x.pending]
                    raise FusionError(
                        f"StreamingFuser: sensor(s) {silent} sent no reading within {self._max_skew_ns / 1e9:g} s "
                        f"of the first reading; check their topics or raise max_skew_s."
                    )
                return []
        else:
            self._fill(s, t, r)
        return self._emit()

    def _first_index_at_or_after(self, t: int) -> int:
        assert self._t0 is not None
        i = max(0, int((t - self._t0) // grid_step_ns(self.rate_hz)) - 1)
        while grid_time(self._t0, i, self.rate_hz) < t:
            i += 1
        return i

    def _fill(self, s: _Sensor, t: int, r: np.ndarray) -> None:
        assert self._t0 is not None
        if s.prev is None:
            s.next_i = self._first_index_at_or_after(t)
            s.start_i = s.next_i
            if all(x.start_i is not None for x in self._sensors.values()):
                emit = max(int(x.start_i) for x in self._sensors.values() if x.start_i is not None)
                self._emit_i = emit
                for x in self._sensors.values():
                    while x.rows and x.rows[0][0] < emit:
                        x.rows.popleft()
        else:
            tp, rp = s.prev
            gap = (t - tp) > s.max_gap_ns
            while True:
                ti = grid_time(self._t0, s.next_i, self.rate_hz)
                if ti >= t:
                    break
                if self._emit_i is None or s.next_i >= self._emit_i:
                    if gap:
                        s.gaps.setdefault(tp, [t, 0])
                        s.rows.append((s.next_i, np.full(s.width, np.nan), tp))
                    else:
                        v = self._bin_mean(s, ti) if s.mean else None
                        if v is None:
                            # The method's equation; the same float64 operations as grid.interpolate_values.
                            a, b, d = float(t - ti), float(ti - tp), float(t - tp)
                            v = (rp * a + r * b) / d
                        if s.summary is not None:
                            v = np.concatenate((v, self._summary(s, s.summary, ti, v)))
                        s.rows.append((s.next_i, v, None))
                s.next_i += 1
        s.prev = (t, r)
        if s.mean or s.summary is not None:
            s.window.append((t, r))
            keep = max(self._width if s.mean else 0, window_ns(s.summary) if s.summary is not None else 0)
            lo = grid_time(self._t0, s.next_i, self.rate_hz) - keep
            while s.window and s.window[0][0] <= lo:
                s.window.popleft()

    def _summary(self, s: _Sensor, summary: Summary, ti: int, v: np.ndarray) -> np.ndarray:
        """``s``'s summary of its readings in ``(ti - window, ti]``, as `fusion.summaries`
        computes it for the batch path (the same call on the same window); NaN where ``v``
        has a NaN or the window holds too few readings."""
        w = window_ns(summary)
        sel = [(tr, rr) for tr, rr in s.window if ti - w < tr <= ti]
        n_cols = s.width - len(v)
        if not np.isfinite(v).all() or len(sel) < needed_readings(w, s.period_ns):
            return np.full(n_cols, np.nan)
        ts = np.array([tr for tr, _ in sel], dtype=np.int64)[None, :]
        xs = np.stack([rr for _, rr in sel])[None, :, :]
        return summarise(ts, xs, summary.stats, summary.bands_hz)[0]

    def _bin_mean(self, s: _Sensor, ti: int) -> np.ndarray | None:
        """The mean of ``s``'s readings in ``(ti - W, ti]``, summed as `grid.bin_means` does; None if none."""
        acc: np.ndarray | None = None
        n = 0
        for tr, rr in s.window:
            if ti - self._width < tr <= ti:
                acc = (np.zeros(len(rr), dtype=np.float64) if acc is None else acc) + rr
                n += 1
        return None if acc is None else acc / n

    def _emit(self) -> list[FusedRow]:
        out: list[FusedRow] = []
        if self._emit_i is None or self._t0 is None:
            return out
        sensors = list(self._sensors.values())
        while True:
            i = self._emit_i
            complete = all(x.rows and x.rows[0][0] == i for x in sensors)
            if not complete and max(len(x.rows) for x in sensors) <= self._max_rows:
                break
            parts = []
            for x in sensors:
                if x.rows and x.rows[0][0] == i:
                    _, v, g = x.rows.popleft()
                    if g is not None:
                        x.gaps[g][1] += 1
                    parts.append(v)
                else:
                    parts.append(np.full(x.width, np.nan))
            if not complete:
                self._forced += 1
            values = np.concatenate(parts)
            out.append(FusedRow(i, grid_time(self._t0, i, self.rate_hz), values, bool(np.isfinite(values).all())))
            self._emit_i = i + 1
        return out

    @property
    def gaps(self) -> list[Gap]:
        """Gaps that invalidated emitted rows so far (sensor order, then time)."""
        return [
            Gap(x.name, tp, end, x.max_gap_ns, rows)
            for x in self._sensors.values()
            for tp, (end, rows) in sorted(x.gaps.items())
            if rows
        ]

    @property
    def warnings(self) -> list[str]:
        """Clipped values, gaps, dropped out-of-order readings, rows emitted without a sensor."""
        w = [m for x in self._sensors.values() for m in x.pre.warnings(x.readings)]
        w += gap_warnings(self.gaps, self._t0 or 0)
        for x in self._sensors.values():
            if x.dropped:
                w.append(f"Sensor {x.name!r}: {x.dropped} reading(s) not later than the previous one were dropped.")
        if self._forced:
            w.append(
                f"{self._forced} row(s) were emitted invalid because a sensor lagged more than "
                f"{self._max_skew_ns / 1e9:g} s behind the others."
            )
        return w


def fuse_streaming(
    recording: Recording,
    profile: Profile,
    *,
    rate_hz: float | None = None,
    max_gap_factor: float | None = None,
    trim_s: float | None = None,
    periods_ns: Mapping[str, float] | None = None,
    order: Sequence[str] | None = None,
) -> FusedFrame:
    """Replay a recording through a `StreamingFuser` and collect a `FusedFrame` (to check or
    benchmark the online path against `fuse`).

    ``order`` lists sensor names in arrival order (each name as often as its stream has
    readings); default: all readings merged by time. ``periods_ns`` as for `fuse`.
    """
    periods = nominal_periods(recording, profile, periods_ns)
    fuser = StreamingFuser(
        profile,
        periods_ns=periods,
        rate_hz=rate_hz,
        max_gap_factor=max_gap_factor,
        fields={s.name: recording.streams[s.name].fields for s in profile.sensors},
    )
    names = [s.name for s in profile.sensors]
    streams = [recording.streams[n] for n in names]
    if order is None:
        which = np.concatenate([np.full(len(s), k) for k, s in enumerate(streams)])
        times = np.concatenate([s.t_ns for s in streams])
        seq = which[np.argsort(times, kind="stable")].tolist()
    else:
        pos = {n: k for k, n in enumerate(names)}
        seq = [pos[n] for n in order]
    cursor = [0] * len(streams)
    rows: list[FusedRow] = []
    for k in seq:
        s, j = streams[k], cursor[k]
        cursor[k] = j + 1
        rows.extend(fuser.push(names[k], int(s.t_ns[j]), s.values[j]))
    if not rows:
        raise FusionError(
            f"The sensor streams of {recording.meta.path} gave no fused row; they do not overlap on the grid."
        )
    t = np.array([r.t_ns for r in rows], dtype=np.int64)
    x = np.stack([r.values for r in rows])
    return build_frame(
        t,
        x,
        profile,
        recording=recording,
        rate_hz=fuser.rate_hz,
        trim_s=profile.trim_s if trim_s is None else float(trim_s),
        warnings=fuser.warnings,
    )
