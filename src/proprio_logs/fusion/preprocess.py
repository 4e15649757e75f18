"""Per-sensor preprocessing (the method's Phi_j), on each stream's native time base.

One `Preprocessor` per profile sensor serves both paths: `batch` transforms a whole stream with
numpy, `step` transforms one reading at a time, and both compute the same numbers (bit-for-bit
for scaling and quaternion signs; the filter and trigonometry within a few ulps). It picks the
sensor's raw columns, runs its kind's step (`PREPROCESSORS`, by the key the kind names:
`proprio_logs.profiles.kinds.Sensor.preprocessor`), then scales where the sensor has a range:

- ``values`` (JointState, fields): the raw values as they are.
- a sensor with ``lo``/``hi`` (`Sensor.scaling`): ``(x - lo) / (hi - lo)``, clipped to
  ``[0, 1]``; clipped values are counted per attribute. `warnings` reports an attribute when
  its clipped readings say the range is wrong for this robot: at least `CLIP_SHARE` of them, or
  one beyond the range by more than `CLIP_EXCESS` of its width (a unit, offset or sign error). A
  rare reading just past the range (a motor's peak current while a person drags the robot) is
  the range doing its job and is not reported.
- ``imu`` ``raw``: the vector as measured; the orientation quaternion (W, X, Y, Z) made
  sign-continuous (q and -q are one rotation: a reading is negated when its dot product with
  the previous finite reading is negative; the first is negated when its W is negative).
- ``imu`` ``euler``: roll, pitch, yaw (X, Y, Z, radians) of the normalised quaternion, unwrapped
  over time like `numpy.unwrap` so a +-pi wrap never looks like motion.
- ``imu`` ``low``: a causal 2nd-order Butterworth low-pass (`fusion.filters`: scipy's ``butter`` and
  ``lfilter`` without scipy's import, `batch` block by block, `step` by the recursion) at
  ``cutoff_hz``, designed for the sensor's nominal rate (1 / its period). The filter starts in
  steady state on the first reading and restarts the same way after every gap (readings further
  apart than ``max_gap_ns``) and after non-finite readings. ``high`` = raw - low.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from proprio_logs.errors import FusionError
from proprio_logs.fusion import filters
from proprio_logs.profiles.kinds import Registry, Sensor
from proprio_logs.profiles.sensors import IMU_FIELDS, ImuOutput, ImuSensor

FILTER_ORDER = 2
CLIP_SHARE = 0.01
CLIP_EXCESS = 0.25
_AXES = ("x", "y", "z")
_QUAT = ("w", "x", "y", "z")


def _column_index(fields: Sequence[str], wanted: Sequence[str], sensor: str) -> np.ndarray:
    missing = [f for f in wanted if f not in fields]
    if missing:
        raise FusionError(
            f"Stream of sensor {sensor!r} lacks the field(s) {missing} its profile needs "
            f"(the stream has {list(fields)}); open the recording with the same profile you fuse with."
        )
    pos = {f: i for i, f in enumerate(fields)}
    return np.array([pos[f] for f in wanted], dtype=np.intp)


def quaternion_signs(q: np.ndarray) -> np.ndarray:
    """float64[n] of +-1 that make ``q * sign`` sign-continuous (NaN rows get +1).

    The first finite quaternion is negated when W < 0; every later finite one when its dot
    product with the previous finite raw quaternion is negative (relative to that one's sign).
    """
    signs = np.ones(len(q))
    fin = np.flatnonzero(np.isfinite(q).all(axis=1))
    if len(fin) == 0:
        return signs
    qf = q[fin]
    flips = np.zeros(len(fin), dtype=np.int64)
    flips[0] = qf[0, 0] < 0
    flips[1:] = np.einsum("ij,ij->i", qf[1:], qf[:-1]) < 0
    signs[fin] = np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)
    return signs


def euler_angles(q: np.ndarray) -> np.ndarray:
    """float64[n, 3] roll, pitch, yaw (radians, ZYX convention) of quaternions ``[n, 4]`` (W, X, Y, Z)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)


def _unwrap_step(p: np.ndarray, prev: np.ndarray, corr: np.ndarray) -> np.ndarray:
    """One step of `numpy.unwrap` (period 2 pi): the new cumulative correction."""
    dd = p - prev
    ddmod = np.mod(dd + np.pi, 2 * np.pi) - np.pi
    ddmod = np.where((ddmod == -np.pi) & (dd > 0), np.pi, ddmod)
    ph = ddmod - dd
    ph = np.where(np.abs(dd) < np.pi, 0.0, ph)
    return corr + ph


def _segment_starts(t_ns: np.ndarray, finite: np.ndarray, max_gap_ns: float) -> np.ndarray:
    """bool[n]: readings where the low-pass restarts (first, after a gap, after a non-finite one)."""
    start = np.zeros(len(t_ns), dtype=bool)
    if len(t_ns):
        start[0] = True
        start[1:] = (np.diff(t_ns) > max_gap_ns) | ~finite[:-1]
    return start & finite


class Step(Protocol):
    """A kind's own transform of a sensor's raw columns (in `Sensor.raw_fields` order) into its
    `Sensor.value_attributes`; made as ``factory(sensor, period_ns=..., max_gap_ns=...)``.
    `batch` may return (and the `Preprocessor` then scales in place) its own ``raw``."""

    def batch(self, t_ns: np.ndarray, raw: np.ndarray) -> np.ndarray:
        """float64[n, attributes] from ``t_ns`` int64[n] and ``raw`` float64[n, columns]."""
        ...

    def step(self, t_ns: int, raw: np.ndarray, gap: bool) -> np.ndarray:
        """float64[attributes] of one reading; ``gap``: it follows a gap (restart any state)."""
        ...


PREPROCESSORS: Registry[Callable[..., Step]] = Registry("preprocessor")
"""Key (a sensor kind's `Sensor.preprocessor`) -> what makes its `Step` (a class)."""


class Values:
    """The raw values as they are (the ``values`` step: joint states, fields)."""

    def __init__(self, sensor: Sensor, *, period_ns: float, max_gap_ns: float) -> None:
        pass

    def batch(self, t_ns: np.ndarray, raw: np.ndarray) -> np.ndarray:
        return raw

    def step(self, t_ns: int, raw: np.ndarray, gap: bool) -> np.ndarray:
        return raw


PREPROCESSORS.add("values", Values)


class ImuSteps:
    """The ``imu`` step: each output of an `ImuSensor` from its field (module docstring)."""

    def __init__(self, sensor: ImuSensor, *, period_ns: float, max_gap_ns: float) -> None:
        self.sensor = sensor
        self.max_gap_ns = max_gap_ns
        raw = sensor.raw_fields
        self._field_cols = {
            f: np.array([raw.index(f"{f}.{c}") for c in (_QUAT if f == "orientation" else _AXES)])
            for f in IMU_FIELDS
            if f"{f}.{'w' if f == 'orientation' else 'x'}" in raw
        }
        self._filters: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        fs = 1e9 / period_ns
        for o in sensor.outputs:
            if o.transform in ("low", "high") and o.cutoff_hz is not None and o.cutoff_hz not in self._filters:
                if not o.cutoff_hz < fs / 2:
                    raise FusionError(
                        f"Sensor {sensor.name!r} output {o.name!r}: cutoff_hz {o.cutoff_hz} must be below "
                        f"half the sensor's rate ({fs:.3g} Hz / 2); lower cutoff_hz in the profile."
                    )
                b, a = filters.butter(FILTER_ORDER, o.cutoff_hz, fs)
                self._filters[o.cutoff_hz] = (b, a, filters.lfilter_zi(b, a))
        # streaming state
        self._q_prev: np.ndarray | None = None
        self._q_sign = 1.0
        self._eu_prev: np.ndarray | None = None
        self._eu_corr = np.zeros(3)
        self._z: dict[float, np.ndarray | None] = {c: None for c in self._filters}

    def _outputs(
        self,
        raw: np.ndarray,
        orientation: Callable[[np.ndarray, ImuOutput], np.ndarray],
        lowpass: Callable[[np.ndarray, float], np.ndarray],
    ) -> np.ndarray:
        """Every output of ``raw`` (one reading or [n, columns]); each low-pass computed once."""
        parts: list[np.ndarray] = []
        lows: dict[tuple[str, float], np.ndarray] = {}
        for o in self.sensor.outputs:
            x = raw[..., self._field_cols[o.field]]
            if o.field == "orientation":
                parts.append(orientation(x, o))
            elif o.transform == "raw":
                parts.append(x)
            else:
                assert o.cutoff_hz is not None
                key = (o.field, o.cutoff_hz)
                if key not in lows:
                    lows[key] = lowpass(x, o.cutoff_hz)
                low = lows[key]
                parts.append(low if o.transform == "low" else x - low)
        return np.concatenate(parts, axis=-1) if parts else np.zeros((*raw.shape[:-1], 0))

    # ---- batch -------------------------------------------------------------------------------
    def batch(self, t_ns: np.ndarray, raw: np.ndarray) -> np.ndarray:
        return self._outputs(raw, self._batch_orientation, lambda x, cutoff: self._batch_lowpass(t_ns, x, cutoff))

    def _batch_orientation(self, q: np.ndarray, o: ImuOutput) -> np.ndarray:
        if o.transform == "euler":
            eu = euler_angles(q)
            fin = np.isfinite(eu).all(axis=1)
            if fin.any():
                eu[fin] = np.unwrap(eu[fin], axis=0)
            return eu
        return q * quaternion_signs(q)[:, None]

    def _batch_lowpass(self, t_ns: np.ndarray, x: np.ndarray, cutoff: float) -> np.ndarray:
        b, a, zi = self._filters[cutoff]
        finite = np.isfinite(x).all(axis=1)
        out = np.full_like(x, np.nan)
        starts = np.flatnonzero(_segment_starts(t_ns, finite, self.max_gap_ns))
        for k, s in enumerate(starts):
            stop = starts[k + 1] if k + 1 < len(starts) else len(x)
            e = s + int(np.argmin(finite[s:stop])) if not finite[s:stop].all() else stop
            # Started in steady state on x[s], a low-pass (DC gain 1) is x[s] plus the filtered change
            # from it: rounding then scales with the motion, not with gravity (at rest, high = 0).
            out[s:e] = x[s] + filters.lfilter(b, a, x[s:e] - x[s])
        return out

    # ---- streaming ---------------------------------------------------------------------------
    def step(self, t_ns: int, raw: np.ndarray, gap: bool) -> np.ndarray:
        return self._outputs(raw, self._step_orientation, lambda x, cutoff: self._step_lowpass(x, cutoff, gap))

    def _step_orientation(self, q: np.ndarray, o: ImuOutput) -> np.ndarray:
        if not np.isfinite(q).all():
            return np.full(3 if o.transform == "euler" else 4, np.nan)
        if o.transform == "euler":
            eu = euler_angles(q[None, :])[0]
            if self._eu_prev is not None:
                self._eu_corr = _unwrap_step(eu, self._eu_prev, self._eu_corr)
            self._eu_prev = eu
            return eu + self._eu_corr
        if self._q_prev is None:
            self._q_sign = -1.0 if q[0] < 0 else 1.0
        elif float(np.dot(q, self._q_prev)) < 0:
            self._q_sign = -self._q_sign
        self._q_prev = q
        return q * self._q_sign

    def _step_lowpass(self, x: np.ndarray, cutoff: float, gap: bool) -> np.ndarray:
        b, a, zi = self._filters[cutoff]
        if not np.isfinite(x).all():
            self._z[cutoff] = None
            return np.full(3, np.nan)
        z = self._z[cutoff]
        if z is None or gap:
            z = zi[:, None] * x[None, :]
        # scipy's lfilter kernel (direct form II transposed), same operation order.
        y = z[0] + b[0] * x
        nz = np.empty_like(z)
        for k in range(len(z) - 1):
            nz[k] = z[k + 1] + x * b[k + 1] - y * a[k + 1]
        nz[-1] = x * b[-1] - y * a[-1]
        self._z[cutoff] = nz
        return y


PREPROCESSORS.add("imu", ImuSteps)


class Preprocessor:
    """Turns one sensor's raw readings into its profile values (``attributes``: the sensor's
    `value_attributes`, in order; its summaries, if any, are computed on the grid from these).

    ``fields`` are the stream's column names; ``period_ns`` the sensor's nominal reading period
    (sets the filter's sampling rate) and ``max_gap_ns`` the gap limit (restarts the filter).
    Call either `batch` once per stream or `step` per reading, not both on one instance.
    """

    def __init__(self, sensor: Sensor, fields: Sequence[str], *, period_ns: float, max_gap_ns: float) -> None:
        self.sensor = sensor
        self.attributes: tuple[str, ...] = sensor.value_attributes
        self.max_gap_ns = float(max_gap_ns)
        self.clipped = np.zeros(len(self.attributes), dtype=np.int64)
        self.excess = np.zeros(len(self.attributes), dtype=np.float64)
        self._cols = _column_index(fields, sensor.raw_fields, sensor.name)
        self._lo: np.ndarray | None = None
        self._span: np.ndarray | None = None
        if sensor.scaling is not None:
            lo, hi = sensor.scaling
            self._lo = np.asarray(lo, dtype=np.float64)
            self._span = np.asarray(hi, dtype=np.float64) - self._lo
        self._kind = PREPROCESSORS[sensor.preprocessor](sensor, period_ns=period_ns, max_gap_ns=self.max_gap_ns)
        self._last_t: int | None = None

    def batch(self, t_ns: np.ndarray, values: np.ndarray) -> np.ndarray:
        """float64[n, len(attributes)] from a stream's ``t_ns`` int64[n] and ``values`` [n, d]."""
        raw = np.asarray(values, dtype=np.float64)[:, self._cols]
        return self._scale(self._kind.batch(t_ns, raw))

    def _scale(self, raw: np.ndarray) -> np.ndarray:
        """In place on ``raw`` (the caller's own copy): an hour of 50 Hz joints is 25 MB an array."""
        if self._lo is None or self._span is None:
            return raw
        x = np.subtract(raw, self._lo, out=raw)
        x /= self._span
        outside = np.count_nonzero(x < 0.0, axis=0) + np.count_nonzero(x > 1.0, axis=0)
        self.clipped += outside
        if outside.any():  # how far beyond: only where something was
            with np.errstate(invalid="ignore"):
                beyond = np.fmax(np.nanmax(x, axis=0, initial=-np.inf) - 1.0, -np.nanmin(x, axis=0, initial=np.inf))
            np.fmax(self.excess, beyond, out=self.excess)
        return np.clip(x, 0.0, 1.0, out=x)

    def step(self, t_ns: int, values: np.ndarray) -> np.ndarray:
        """float64[len(attributes)] for one reading (``values`` float[d], the stream's columns)."""
        raw = np.asarray(values, dtype=np.float64)[self._cols]
        gap = self._last_t is not None and (t_ns - self._last_t) > self.max_gap_ns
        self._last_t = t_ns
        v = self._kind.step(t_ns, raw, gap)
        if self._lo is None or self._span is None:
            return v
        x = (v - self._lo) / self._span
        outside = (x < 0.0) | (x > 1.0)
        if outside.any():
            self.clipped += outside
            np.fmax(self.excess, np.fmax(x - 1.0, -x), out=self.excess)
            x = np.clip(x, 0.0, 1.0)
        return x

    # ---- report ------------------------------------------------------------------------------
    def warnings(self, n_readings: int | None = None) -> list[str]:
        """Sentences about clipped values (attribute: count) where they suggest a wrong range."""
        share = self.clipped / n_readings if n_readings else np.zeros(len(self.clipped))
        wrong = (self.clipped > 0) & ((share >= CLIP_SHARE) | (self.excess > CLIP_EXCESS) | (not n_readings))
        if not wrong.any():
            return []
        of = f" of {n_readings}" if n_readings is not None else ""
        parts = [f"{a} {int(c)}{of} readings" for a, c, w in zip(self.attributes, self.clipped, wrong) if w]
        return [
            f"Sensor {self.sensor.name!r}: readings outside the profile's lo/hi range were clipped to [0, 1]: "
            f"{', '.join(parts)}. Check the profile's ranges for this robot (sign conventions differ between data sets)."
        ]
