"""Physical cross-check of a wheeled base: wheel odometry against the IMU and against the command.

The per-step classifier learns what commanded motion looks like; two failures leave signatures
it may never have seen: a drag on a slick floor (the wheels keep turning as commanded and slip;
only the IMU feels the body being pulled) and a blocked base (the wheels stall against an
obstacle). Both are physics, checked here with what the recording holds:

* **slip**: the base's velocity from the IMU (linear acceleration minus gravity, rotated with the
  IMU's orientation, integrated) and its yaw rate (gyro) are compared with the motion the wheel
  velocities imply. The wheel-to-body map ``A`` (3x3: wheel rad/s -> vx, vy m/s, wz rad/s) is
  fitted on the recording itself by robust least squares, so no wheel geometry is assumed.
  Integration drift and IMU bias are removed by a zero-phase 2nd-order high-pass on both sides
  (a ramp passes a 2nd-order high-pass as zero); the residual ``HP(imu - A @ wheels)`` is the
  slip velocity. The slip is integrated where the IMU's unexplained acceleration is a jolt (an
  impulse: a grab, a push) *or* where the base's velocity change over `VELOCITY_WINDOW_S`, from
  the IMU (bias removed) against the wheels, drifts apart (a pull that builds up slowly on a
  slick floor, which never jolts). Both thresholds are multiples of the recording's own noise
  floor, measured on its quiet stretches (the base at rest or its wheels turning steadily), not
  fixed m/s^2: a noisier IMU or a rougher floor raises them. Where the wheels' currents show a
  new load (`wheel_load`), the velocity-level threshold along their motion is lower: two sensors
  that agree need less of each. The wheel map is refitted without the windows the first fit
  finds slipping (a pull whose wheels stop under it bends the first).
* **side motion**: the base moves across its command (a sideways push the wheels give way to)
  by more than `SIDE_FRACTION` of its own typical speed.
* **stall**: a move is commanded but the wheels are (nearly) still, or they lose most of their
  speed at once and stay slow (`blocked_base`: with little traction they keep spinning against
  the obstacle, and a 10 Hz IMU misses the impact itself).

* **onset** (`load_onset`): where the robot reports wheel currents, each deviation starts where
  the wheels' load changed. A pull or push loads the wheels at once (their controller fights it),
  while the body's speed, and so the IMU and the odometry, change only once the force overcomes
  the floor's grip: on a slick floor a pull that builds up over 1-2 s slows the body by a few cm/s
  in its first half second, under the accelerometer's noise.

The findings become per-step pseudo-predictions (``standing`` where the wheels are still, the
direction of the slip where the body moves otherwise than its wheels, the command elsewhere)
that go through the same `find_deviations` as the classifier's, so lag and flicker rules hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from proprio_logs.analyze.deviations import find_deviations
from proprio_logs.profiles import BASE_TWIST, JointStateSensor, Profile
from proprio_logs.types import Deviation, Predictions, Recording


def axis_labels(twist: dict[str, tuple[float, float, float]]) -> np.ndarray:
    """object[3, 2]: [axis (vx, vy, wz), sign (-, +)] -> the class whose unit twist points that
    way (within 30 degrees), None where the profile has no such class."""
    out = np.full((3, 2), None, dtype=object)
    for axis in range(3):
        for k, sign in enumerate((-1.0, 1.0)):
            best, best_cos = None, math.cos(math.radians(30))
            for name, t in twist.items():
                v = np.asarray(t, dtype=np.float64)
                n = float(np.linalg.norm(v))
                cos = sign * v[axis] / n if n > 0 else 0.0
                if cos >= best_cos:
                    best, best_cos = name, cos
            out[axis, k] = best
    return out


GRAVITY = 9.80665
SLIP_MS = 0.3
"""Slip speed (m/s) above which the IMU overrules the wheels; a drag slips 0.6-0.8 m/s."""
SLIP_RADS = 0.3
"""Residual yaw rate (rad/s) above which the gyro overrules the wheels (the gyro does not drift)."""
WHEEL_SLOW_FRACTION = 0.3
"""Wheels creeping under this fraction of their typical speed may be a stalled base (see below)."""
IDLE_FRACTION = 0.08
"""Wheels count as still below this fraction of their 95th-percentile speed (floor 0.05 rad/s)."""
STILL_FRACTION = 0.2
"""The base counts as still below this fraction of its typical moving speed (see `body_labels`)."""
HIGHPASS_HZ = 0.05
IMPULSE_SIGMAS = 25.0
"""Unexplained base acceleration that marks a jolt (someone grabs or pushes the base), in noise
floors (`noise_floor` of the unexplained acceleration on quiet steps; ~2 m/s^2 on our simulator)."""
FIT_SIGMAS = 50.0
"""Base acceleration that keeps a step out of the wheel-map fit, in noise floors of the
accelerometer at rest (~2 m/s^2 on our simulator)."""
VELOCITY_WINDOW_S = 1.0
"""Window (s) of the velocity-level comparison: the IMU's velocity change against the wheels'."""
VELOCITY_SIGMAS = 17.0
"""Velocity-change disagreement that marks a slip, in noise floors of that disagreement over
windows of quiet steps (~0.5 m/s on our simulator, whose clean recordings reach 16 noise floors;
a slick-floor pull reaches 20-50)."""
VELOCITY_SIGMAS_LOADED = 9.0
"""... or this many where the wheels carry a new load (`wheel_load`): two sensors that agree (the
wheels' currents say something pushes or pulls, the IMU that the body moves otherwise than its
wheels) need less of each. A slick-floor pull on a noisy IMU reaches 13 noise floors, clean
recordings 17 (on 20 of them; under 9 where their wheels are loaded)."""
VELOCITY_HOLD_S = 0.3
"""...for at least this long (a floor's wobble crosses it for a moment, a pull stays)."""
SIDE_FRACTION = 0.2
"""Motion across the command, as a fraction of the recording's typical speed, that is a deviation
(a push: 0.6-0.8 on our simulator; clean recordings stay under 0.03 once the wheel map's own
sideways share is taken off) ..."""
SIDE_SIGMAS = 20.0
"""... and at least this many noise floors of that sideways motion over the moving steps."""
LEAK_S = 2.0
"""Time constant (s) over which an integrated slip velocity is forgotten (unless held)."""
STEADY_RADS2 = 0.5
"""Wheels whose speed changes slower than this (rad/s^2) turn steadily: a slip is held."""
SMOOTH_S = 0.5
DETREND_S = 21.0
"""Running-median window (s) that removes the gyro's bias from the yaw residual."""
"""Centred moving average of the residual (s): integrated IMU noise, not motion, lives above 2 Hz."""


@dataclass(frozen=True)
class BaseMotion:
    """Physical signals on the prediction grid (float64[n] each, NaN where not computable)."""

    t_ns: np.ndarray
    wheel_speed: np.ndarray
    """rad/s, Euclidean norm of the wheel velocities."""
    idle_threshold: float
    residual: np.ndarray
    """float64[n, 3]: slip vx, vy (m/s, base frame) and wz (rad/s)."""
    body: np.ndarray
    """float64[n, 3]: the base's motion, wheel odometry plus slip (vx, vy m/s, wz rad/s)."""
    fit: np.ndarray
    """float64[3, n_wheels]: the fitted wheel-to-body map A."""
    wheels: np.ndarray | None = None
    """float64[n, n_wheels]: the wheel velocities (rad/s) on the grid, for `off_pattern`."""
    steady: np.ndarray | None = None
    """bool[n]: the wheels turn at a steady speed (`STEADY_RADS2`); None: derive from ``wheel_speed``."""

    def steady_steps(self) -> np.ndarray:
        """``steady``, or where the wheels turn (above ``idle_threshold``) at a steady speed."""
        if self.steady is not None:
            return self.steady
        speed = np.nan_to_num(self.wheel_speed, nan=0.0)
        rate = 1e9 / float(np.median(np.diff(self.t_ns))) if len(self.t_ns) > 1 else 1.0
        return (speed > self.idle_threshold) & (np.abs(np.gradient(speed) * rate) < STEADY_RADS2)


def wheel_joints(profile: Profile) -> tuple[str, tuple[str, ...]] | None:
    """``(joint-state topic, wheel joint names)`` of a profile, or None for a base without wheels.

    Wheels are the joint names containing "wheel" in any JointState sensor of the profile (Pepper:
    the wheel currents name them); their velocities are read from the topic of the profile's
    position sensor (``/joint_states``).
    """
    js = [s for s in profile.sensors if isinstance(s, JointStateSensor)]
    names = tuple(dict.fromkeys(n for s in js for n in s.names if "wheel" in n.lower()))
    pos = [s for s in js if s.field == "position"]
    if not names or not pos:
        return None
    return pos[0].topic, names


WHEEL_STREAMS = ("wheel_velocity", "wheel_position")


def wheel_sensors(profile: Profile) -> tuple[JointStateSensor, ...]:
    """Sensors that decode the wheel velocities and positions (stream names `WHEEL_STREAMS`).

    Added to a profile's own sensors they come out of the same pass over the recording as the
    labelled streams (`label_recording(..., extra_sensors=...)`); empty for a base without wheels.
    """
    found = wheel_joints(profile)
    if found is None:
        return ()
    topic, names = found
    unit = ((-1.0,) * len(names), (1.0,) * len(names))
    return tuple(
        JointStateSensor(name, topic, fld, names, f"{name}_", *unit)  # type: ignore[arg-type]
        for name, fld in zip(WHEEL_STREAMS, ("velocity", "position"))
    )


def wheels_from(recording: Recording) -> tuple[np.ndarray, np.ndarray] | None:
    """Wheel velocities (t_ns int64[m], rad/s float64[m, k]) from a recording's wheel streams.

    Uses the JointState ``velocity`` field; differentiates ``position`` where velocities are absent.
    """
    for name in WHEEL_STREAMS:
        s = recording.streams.get(name)
        if s is None:
            continue
        ok = np.isfinite(s.values).all(axis=1)
        if ok.sum() < 10:
            continue
        t, v = s.t_ns[ok], s.values[ok]
        if name == "wheel_position":
            v = np.gradient(v, t.astype(np.float64) / 1e9, axis=0)
        return t, v
    return None


def wheel_currents(recording: Recording, profile: Profile) -> tuple[np.ndarray, np.ndarray] | None:
    """Wheel currents (t_ns int64[m], float64[m, k], the wheels of `wheel_joints`) from the stream
    of the profile's ``effort`` sensor that names every wheel; None where there is none."""
    found = wheel_joints(profile)
    if found is None:
        return None
    names = found[1]
    for sensor in profile.sensors:
        if not isinstance(sensor, JointStateSensor) or sensor.field != "effort":
            continue
        s = recording.streams.get(sensor.name)
        if s is None or not all(n in s.fields for n in names):
            continue
        v = np.stack([s.column(n) for n in names], 1)
        ok = np.isfinite(v).all(axis=1)
        if ok.sum() >= 10:
            return s.t_ns[ok], v[ok]
    return None


def _quat_rotate_inv(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate world vectors ``v`` [n, 3] into the body frame of unit quaternions ``q`` [n, 4] (w, x, y, z)."""
    w, x, y, z = (q[:, i] for i in range(4))
    # rows of R (body -> world); R^T v takes world to body
    r = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        1,
    )
    return np.einsum("nji,nj->ni", r, v)


def _interp(t: np.ndarray, ts: np.ndarray, v: np.ndarray) -> np.ndarray:
    x = t.astype(np.float64)
    xs = ts.astype(np.float64)
    return np.stack([np.interp(x, xs, v[:, k], left=np.nan, right=np.nan) for k in range(v.shape[1])], 1)


def _leaky_sum(decay: np.ndarray, u: np.ndarray) -> np.ndarray:
    """v[0] = 0, v[i] = v[i-1] * decay[i] + u[i]: a first-order recursion with a varying factor
    (scipy.signal.lfilter's are fixed), over Python floats (the same IEEE operations as numpy's,
    one element at a time, ~10x faster than indexing numpy rows)."""
    v, acc = [0.0] * len(u), 0.0
    for i, (d, x) in enumerate(zip(decay.tolist(), u.tolist())):
        if i:
            acc = acc * d + x
            v[i] = acc
    return np.asarray(v, dtype=np.float64).reshape(len(u))


def base_motion(
    t_ns: np.ndarray,
    recording: Recording,
    wheels: tuple[np.ndarray, np.ndarray],
    *,
    imu: str = "imu",
    currents: tuple[np.ndarray, np.ndarray] | None = None,
) -> BaseMotion | None:
    """Wheel speed and slip residual on the grid ``t_ns`` (None without a usable IMU stream).
    With the wheels' ``currents`` (`wheel_currents`), a velocity-level disagreement counts from
    `VELOCITY_SIGMAS_LOADED` where they carry a load they did not before (`wheel_load`)."""
    from proprio_logs.fusion.filters import butter, filtfilt, running_median
    from proprio_logs.fusion.preprocess import quaternion_signs

    s = recording.streams.get(imu)
    need = [f"linear_acceleration.{c}" for c in "xyz"] + [f"orientation.{c}" for c in "wxyz"] + ["angular_velocity.z"]
    if s is None or any(f not in s.fields for f in need) or len(s) < 20 or len(t_ns) < 20:
        return None
    t = np.asarray(t_ns, dtype=np.int64)
    acc = _interp(t, s.t_ns, np.stack([s.column(f"linear_acceleration.{c}") for c in "xyz"], 1))
    q_raw = np.stack([s.column(f"orientation.{c}") for c in "wxyz"], 1)
    q = _interp(t, s.t_ns, q_raw * quaternion_signs(q_raw)[:, None])  # q and -q: the same rotation
    gz = _interp(t, s.t_ns, s.column("angular_velocity.z")[:, None])[:, 0]
    w = _interp(t, wheels[0], wheels[1])
    ok = np.isfinite(acc).all(1) & np.isfinite(q).all(1) & np.isfinite(gz) & np.isfinite(w).all(1)
    if ok.sum() < 20:
        return None
    idx = np.flatnonzero(ok)
    lo, hi = idx[0], idx[-1] + 1  # the covered span; gaps inside are interpolated over
    tt = t[lo:hi].astype(np.float64) / 1e9
    fill = lambda a: np.stack([np.interp(tt, tt[ok[lo:hi]], a[lo:hi][ok[lo:hi], k]) for k in range(a.shape[1])], 1)  # noqa: E731
    acc_, q_, w_ = fill(acc), fill(q), fill(w)
    gz_ = fill(gz[:, None])[:, 0]
    q_ /= np.linalg.norm(q_, axis=1, keepdims=True)
    g = float(np.median(np.linalg.norm(acc_, axis=1))) or GRAVITY
    lin = acc_ - _quat_rotate_inv(q_, np.tile([0.0, 0.0, g], (len(q_), 1)))
    # Accelerometer bias: the median acceleration while the wheels are still (the base at rest;
    # a drag at constant speed has no acceleration either), removed before integrating.
    wspeed = np.linalg.norm(w_, axis=1)
    at_rest = wspeed < max(0.05, IDLE_FRACTION * float(np.percentile(wspeed, 95)))
    lin = lin - np.median(lin[at_rest] if at_rest.sum() >= 20 else lin, axis=0)
    fit_jolt = FIT_SIGMAS * noise_floor(lin[:, :2], at_rest, floor=0.01)
    dt = np.diff(tt, prepend=tt[0])
    vel = np.cumsum(lin[:, :2] * dt[:, None], axis=0)
    y = np.column_stack([vel, gz_])
    rate = 1.0 / float(np.median(np.diff(tt)))
    b, a = butter(2, HIGHPASS_HZ, rate, "high")
    hy = filtfilt(b, a, y)
    hw = filtfilt(b, a, w_)
    # Fit on time derivatives (accelerations), only where the wheels clearly speed up or slow
    # down (the moves' ramps) and away from jolts (|acceleration| > fit_jolt, which no
    # commanded ramp reaches): a drag moves the body while the wheels keep their speed, so it
    # cannot bend the fit. Then refit without the worst-fitting third.
    dy, dw = np.gradient(hy, axis=0), np.gradient(hw, axis=0)
    mag = np.linalg.norm(dw, axis=1)
    jolted = (
        np.convolve((np.linalg.norm(lin[:, :2], axis=1) > fit_jolt).astype(float), np.ones(2 * int(rate) + 1), "same")
        > 0
    )
    # after a jolt the base's motion is unknown until its wheels next stop (a drag, its release)
    since_jolt = np.maximum.accumulate(np.where(jolted, np.arange(len(jolted)), -1))
    since_rest = np.maximum.accumulate(np.where(at_rest, np.arange(len(at_rest)), -1))
    jolted |= (since_jolt >= 0) & (since_jolt > since_rest)
    calm = mag[~jolted] if (~jolted).sum() >= 20 else mag
    keep = (mag > 0.2 * max(float(np.percentile(calm, 99)), 1e-9)) & ~jolted
    a_map = _fit_map(dw, dy, keep)
    steady = ~at_rest & (np.abs(np.gradient(wspeed, tt)) < STEADY_RADS2)
    quiet = at_rest | steady
    window = max(2, int(round(VELOCITY_WINDOW_S * rate)))
    # A pull that never jolts (a slick floor) bends the fit where the wheels stop under it: refit
    # without the windows the first fit's velocity-level check finds slipping.
    loaded = None if currents is None else wheel_load(t[lo:hi], wspeed, steady, currents)
    slipped = _velocity_slip(lin[:, :2], w_ @ a_map[:2].T, tt, quiet, window, loaded)
    if slipped.any() and (keep & ~slipped).sum() >= 3:
        a_map = _fit_map(dw, dy, keep & ~slipped)
    # Slip velocity: the base's acceleration that the wheels do not explain, integrated only
    # around jolts (IMPULSE_SIGMAS noise floors: a grab, a push) and over windows whose velocity
    # change disagrees with the wheels' (VELOCITY_SIGMAS: a slow pull), so sensor error cannot
    # drift. Yaw: the gyro against the wheels' yaw rate, bias removed by a running median (the
    # gyro needs no integration).
    v_wheel = w_ @ a_map[:2].T
    a_res = lin[:, :2] - np.gradient(v_wheel, tt, axis=0)
    jolt = np.linalg.norm(a_res, axis=1) > IMPULSE_SIGMAS * noise_floor(a_res, quiet, floor=0.01)
    reach = max(1, int(round(0.3 * rate)))
    near = np.convolve(jolt.astype(float), np.ones(2 * reach + 1), "same") > 0
    near |= _velocity_slip(lin[:, :2], v_wheel, tt, quiet, window, loaded)
    a_res[~near] = 0.0
    # Hold the slip while the wheels turn at a steady speed (a drag at constant speed leaves no
    # trace in the IMU until it ends); forget it when they change speed (LEAK_S) or rest (4x faster).
    decay = np.where(steady, 1.0, np.exp(-dt / np.where(at_rest, 0.25 * LEAK_S, LEAK_S)))
    v_res = np.column_stack([_leaky_sum(decay, a_res[:, j] * dt) for j in range(a_res.shape[1])])
    yaw = gz_ - w_ @ a_map[2]
    size = max(3, int(round(DETREND_S * rate)) | 1)
    yaw = yaw - running_median(yaw, size)
    res = np.column_stack([v_res, yaw])
    k = max(1, int(round(SMOOTH_S * rate)))
    kernel = np.ones(k) / k
    res = np.column_stack(
        [np.convolve(np.pad(res[:, j], (k // 2, k - 1 - k // 2), mode="edge"), kernel, "valid") for j in range(3)]
    )
    residual = np.full((len(t), 3), np.nan)
    residual[lo:hi] = res
    body = np.full((len(t), 3), np.nan)
    body[lo:hi] = w_ @ a_map.T + res
    speed = np.full(len(t), np.nan)
    speed[lo:hi] = np.linalg.norm(w_, axis=1)
    idle = max(0.05, IDLE_FRACTION * float(np.nanpercentile(speed, 95)))
    wheel_grid = np.full((len(t), w_.shape[1]), np.nan)
    wheel_grid[lo:hi] = w_
    steady_grid = np.zeros(len(t), dtype=bool)
    steady_grid[lo:hi] = steady
    return BaseMotion(t, speed, idle, residual, body, a_map, wheel_grid, steady_grid)


def _fit_map(dw: np.ndarray, dy: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The wheel-to-body map A (3 x wheels) from the wheels' and the base's accelerations on the
    ``keep`` rows, refitted once without the worst-fitting third; zeros with under 3 rows."""
    keep = keep.copy()
    a_map = np.zeros((3, dw.shape[1]))
    scale = np.array([SLIP_MS, SLIP_MS, SLIP_RADS])
    for _ in range(2):
        if keep.sum() < 3:
            break
        # truncated SVD: wheel patterns the recording barely excites (e.g. only forward moves) stay unfitted
        a_map = np.linalg.lstsq(dw[keep], dy[keep], rcond=0.05)[0].T
        err = (np.abs(dy - dw @ a_map.T) / scale).max(axis=1)
        keep &= err <= np.percentile(err[keep], 67)
    return a_map


def noise_floor(x: np.ndarray, quiet: np.ndarray, *, floor: float = 1e-3) -> float:
    """Robust standard deviation (1.4826 x MAD, the largest over columns) of ``x`` [n, k] on the
    ``quiet`` rows (all rows when fewer than 20 are quiet), at least ``floor``."""
    x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
    rows = x[quiet] if int(np.count_nonzero(quiet)) >= 20 else x
    rows = rows[np.isfinite(rows).all(axis=1)]
    if len(rows) < 2:
        return floor
    mad = np.median(np.abs(rows - np.median(rows, axis=0)), axis=0)
    return max(float(1.4826 * mad.max()), floor)


def _velocity_slip(
    lin: np.ndarray,
    v_wheel: np.ndarray,
    tt: np.ndarray,
    quiet: np.ndarray,
    w: int,
    loaded: np.ndarray | None = None,
) -> np.ndarray:
    """bool[n]: steps inside a window of ``w`` steps over which the IMU's velocity change
    (``lin`` [n, 2] integrated, bias removed) and the wheels' (``v_wheel`` [n, 2]) differ by more
    than `VELOCITY_SIGMAS` noise floors of that difference over windows of quiet steps, or, along
    the wheels' motion, `VELOCITY_SIGMAS_LOADED` over windows that end where the wheels are
    ``loaded`` (bool[n]: a pull or an obstacle, which their speed controller fights)."""
    n = len(tt)
    if n <= w:
        return np.zeros(n, dtype=bool)
    dt = np.diff(tt, prepend=tt[0])
    v_imu = np.cumsum(lin * dt[:, None], axis=0)
    dv = np.zeros((n, 2))
    dv[w:] = (v_imu[w:] - v_imu[:-w]) - (v_wheel[w:] - v_wheel[:-w])
    loud = np.concatenate([[0], np.cumsum(~quiet)])
    calm = np.zeros(n, dtype=bool)
    calm[w:] = (loud[w + 1 : n + 1] - loud[1 : n - w + 1]) == 0  # window (i-w, i] all quiet
    floor = noise_floor(dv[w:], calm[w:], floor=0.005)
    trig = np.linalg.norm(dv, axis=1) > VELOCITY_SIGMAS * floor
    if loaded is not None:  # along the wheels' own motion, where a load they fight acts
        speed = np.linalg.norm(v_wheel, axis=1)
        along = np.abs((dv * v_wheel).sum(axis=1)) / np.maximum(speed, 1e-9)
        trig |= loaded & (speed > 0) & (along > VELOCITY_SIGMAS_LOADED * floor)
    trig[:w] = False
    hold = max(1, int(round(VELOCITY_HOLD_S / float(np.median(np.diff(tt))))))
    runs = np.convolve(trig.astype(float), np.ones(hold), "full")[:n] >= hold  # ends of runs of >= hold steps
    trig = np.convolve(runs.astype(float)[::-1], np.ones(hold), "full")[:n][::-1] > 0  # the runs themselves
    # a trigger at i covers its whole window (i-w, i]: the slip built up over it
    return np.convolve(trig.astype(float)[::-1], np.ones(w + 1), "full")[:n][::-1] > 0


def _normalisers(v: np.ndarray) -> tuple[float, float]:
    """Typical moving speeds of motions v [n, 3] (floors 0.1 m/s, 0.2 rad/s): the median over the
    steps that move at more than a fifth of the 95th percentile. Not the percentile itself: in a
    short recording a push or a drag can last a tenth of it and set its 95th percentile."""

    def typical(x: np.ndarray, floor: float) -> float:
        x = x[np.isfinite(x)]
        if not len(x):
            return floor
        moving = x[x > 0.2 * float(np.percentile(x, 95))]
        return max(floor, float(np.median(moving)) if len(moving) else 0.0)

    return typical(np.linalg.norm(v[:, :2], axis=1), 0.1), typical(np.abs(v[:, 2]), 0.2)


def body_labels(
    motion: BaseMotion, *, standing: str = "standing", twist: dict[str, tuple[float, float, float]] | None = None
) -> np.ndarray:
    """object[n]: the activity the base performs per step, from physics alone (None: no signal).

    The wheels' odometry says what the base does unless the IMU strongly disagrees (a slip
    above `SLIP_MS` / `SLIP_RADS`: then the IMU-corrected motion). ``standing`` where the wheels
    are still (and nothing drags the base), or where they creep (under `WHEEL_SLOW_FRACTION` of
    their typical speed) while the base is slow (`STILL_FRACTION`) or was jolted (a stalled base
    against an obstacle), or where a slip leaves the base still. Otherwise the dominant
    normalised component of the motion, named by the class whose ``twist`` points that way
    (default `BASE_TWIST`: vx forward/backward, vy left/right, wz rotate_ccw/cw; None where the
    profile has no class for it).
    """
    res = motion.residual
    wheel = motion.body - res
    vn, wn = _normalisers(wheel)
    norm = np.array([vn, vn, wn])

    def speed(v: np.ndarray) -> np.ndarray:
        return np.maximum(np.linalg.norm(v[:, :2], axis=1) / vn, np.abs(v[:, 2]) / wn)

    finite = np.isfinite(motion.body).all(1) & np.isfinite(motion.wheel_speed)
    body = np.where(finite[:, None], motion.body, 0.0)
    wheel = np.where(finite[:, None], wheel, 0.0)
    res = np.where(finite[:, None], res, 0.0)
    slip = (np.linalg.norm(res[:, :2], axis=1) > SLIP_MS) | (np.abs(res[:, 2]) > SLIP_RADS)
    moving = np.where(slip[:, None], body, wheel)
    scores = np.abs(moving) / norm
    k = np.argmax(scores, axis=1)
    sign = moving[np.arange(len(moving)), k] > 0
    labels = axis_labels(BASE_TWIST if twist is None else twist)[k, sign.astype(int)].astype(object)
    idle = motion.wheel_speed < motion.idle_threshold
    creeping = ~idle & (speed(wheel) < WHEEL_SLOW_FRACTION)
    still = (
        (idle & ~slip)
        | (creeping & (slip | (speed(body) < STILL_FRACTION)))  # a stalled base: its jolt is the impact
        | (slip & (speed(body) < STILL_FRACTION))
    )
    labels[still] = standing
    labels[~finite] = None
    return labels


def side_motion(
    labels: np.ndarray,
    motion: BaseMotion,
    commanded: tuple[str | None, ...],
    *,
    twist: dict[str, tuple[float, float, float]] | None = None,
) -> np.ndarray:
    """``labels`` where the base does what is commanded, except where it also moves *across* the
    command by more than `SIDE_FRACTION` of its typical speed (and `SIDE_SIGMAS` noise floors)
    beyond the sideways share of its wheels' speed under that command (a sideways push the wheels give way to): there the class of that
    sideways direction."""
    tw = BASE_TWIST if twist is None else twist
    wheel = motion.body - motion.residual
    vn, wn = _normalisers(wheel)
    # The wheels' own odometry (a push on a grippy floor back-drives them sideways); the IMU's
    # sideways slip estimate is left out: integrated over a slow pull it wanders sideways too.
    bw = np.nan_to_num(wheel / np.array([vn, vn, wn]))
    cmd = np.asarray(commanded, dtype=object)
    classes = {c for c in commanded if c is not None}
    u = np.zeros_like(bw)
    for c in classes:
        v = np.asarray(tw.get(c, (0.0, 0.0, 0.0)), dtype=np.float64)
        if np.linalg.norm(v) > 0:
            u[cmd == c] = v / np.linalg.norm(v)
    along_w = (bw * u).sum(axis=1)
    perp = bw - along_w[:, None] * u
    # Measured against the recording's own sideways motion under the same command: a wheel map
    # fitted on few move directions turns part of the wheels' speed sideways, in proportion to
    # it; that share (per command, the median over the straighter half of its moving steps) is
    # taken off, the excess counts.
    for c in classes:
        rows = (cmd == c) & u.any(axis=1)
        fast = rows & (along_w > 0.3)
        if fast.sum() >= 10:
            # from the straighter half of those steps: a push can last half a short recording's move
            ratio = perp[fast] / along_w[fast, None]
            size = np.linalg.norm(ratio, axis=1)
            perp[rows] -= np.median(ratio[size <= np.median(size)], axis=0) * along_w[rows, None]
    moving = u.any(axis=1) & np.isfinite(motion.wheel_speed) & (motion.wheel_speed > motion.idle_threshold)
    # its noise from step-to-step changes: a push can be most of a short recording's moving steps
    jitter = noise_floor(np.diff(perp, axis=0), moving[1:] & moving[:-1], floor=1e-4) / math.sqrt(2.0)
    limit = max(SIDE_FRACTION, SIDE_SIGMAS * jitter)
    across = (np.linalg.norm(perp, axis=1) > limit) & u.any(axis=1)
    across &= np.asarray(np.asarray(labels, dtype=object) == cmd, dtype=bool) & (cmd != None)  # noqa: E711 (elementwise)
    if not across.any():
        return labels
    k = np.argmax(np.abs(perp), axis=1)
    sign = perp[np.arange(len(perp)), k] > 0
    out = labels.copy()
    out[across] = axis_labels(tw)[k, sign.astype(int)][across]
    return out


OFF_FRACTION = 0.25
"""Wheels turning off their command's own pattern by this share of their speed ..."""
OFF_SIGMAS = 20.0
"""... and by this many noise floors of that share's step-to-step jitter ..."""
OFF_SLIP_MS = 0.1
"""... while the IMU's slip across the command is at least this (m/s): a push (see `off_pattern`)."""


def off_pattern(
    labels: np.ndarray,
    motion: BaseMotion,
    commanded: tuple[str | None, ...],
    *,
    twist: dict[str, tuple[float, float, float]] | None = None,
) -> np.ndarray:
    """``labels`` where the wheels turn in their command's own pattern; where they turn off it,
    the class of the direction across the command in which the IMU's slip points.

    A recording that drives in one direction only leaves its fitted wheel map blind to the others
    (`base_motion`'s truncated fit), so a sideways push the wheels give way to is no motion to
    `side_motion`. Without any geometry, the wheels still show it: per command, their direction
    in wheel space (the median over the steps nearest the first median, so a push over most of a
    short move does not set it) and, per step, the share of their speed off that direction. The
    IMU gives the way; only steps labelled as commanded change."""
    w = motion.wheels
    if w is None:
        return labels
    tw = BASE_TWIST if twist is None else twist
    speed = np.linalg.norm(np.nan_to_num(w), axis=1)
    moving = np.isfinite(w).all(axis=1) & (speed > motion.idle_threshold)
    cmd = np.asarray(commanded, dtype=object)
    res = np.nan_to_num(motion.residual)
    names = axis_labels(tw)
    out = labels.copy()
    for c in {c for c in commanded if c is not None}:
        v = np.asarray(tw.get(c, (0.0, 0.0, 0.0)), dtype=np.float64)
        rows = (cmd == c) & moving
        if np.linalg.norm(v) == 0 or rows.sum() < 10:
            continue
        unit = np.zeros_like(w)
        unit[rows] = w[rows] / speed[rows, None]
        u = np.median(unit[rows], axis=0)
        for _ in range(2):  # from the steps nearest the pattern, then again
            u /= max(float(np.linalg.norm(u)), 1e-12)
            share = np.linalg.norm(unit - (unit @ u)[:, None] * u, axis=1)
            u = np.median(unit[rows & (share <= np.median(share[rows]))], axis=0)
        u /= max(float(np.linalg.norm(u)), 1e-12)
        share = np.linalg.norm(unit - (unit @ u)[:, None] * u, axis=1)
        pairs = rows[1:] & rows[:-1]
        jitter = noise_floor(np.diff(share)[:, None], pairs, floor=1e-4) / math.sqrt(2.0)
        vhat = v / np.linalg.norm(v)
        lateral = (res - (res @ vhat)[:, None] * vhat)[:, :2]  # the IMU's slip across, in the plane
        strong = np.linalg.norm(lateral, axis=1) >= OFF_SLIP_MS
        hit = rows & (share > max(OFF_FRACTION, OFF_SIGMAS * jitter)) & strong
        hit &= np.asarray(out == c, dtype=bool)
        if not hit.any():
            continue
        k = np.argmax(np.abs(lateral), axis=1)
        sign = lateral[np.arange(len(lateral)), k] > 0
        out[hit] = names[k, sign.astype(int)][hit]
    return out


BLOCK_FRACTION = 0.6
"""Under one motion command, wheels whose speed falls below this fraction of its level within
`BLOCK_S` have hit something: a commanded slow-down is jerk- and acceleration-limited (NAOqi's
MaxAccXY) and needs 0.9 s or more to lose that much."""
BLOCK_S = 0.3
BLOCK_RECOVER = 0.8
"""... and the base counts as blocked until they are back to this fraction of that level."""


def blocked_base(
    labels: np.ndarray, motion: BaseMotion, commanded: tuple[str | None, ...], *, standing: str
) -> np.ndarray:
    """``labels`` with ``standing`` where the base was blocked: under one motion command its
    wheels lost `BLOCK_FRACTION` of their speed within `BLOCK_S` and stay below `BLOCK_RECOVER`
    of it (spinning or slipping against an obstacle: with little traction they keep turning, so
    they never look stalled, and a 10 Hz IMU misses the impact itself). Only steps labelled as
    commanded change (a slip or a push the IMU saw keeps its label)."""
    s = np.nan_to_num(motion.wheel_speed, nan=0.0)
    n = len(s)
    if n < 3:
        return labels
    rate = 1e9 / float(np.median(np.diff(motion.t_ns)))
    k = max(1, int(round(BLOCK_S * rate)))
    cmd = np.asarray(["" if c is None else c for c in commanded], dtype=object)
    out = labels.copy()
    bounds = np.concatenate([[0], np.flatnonzero(cmd[1:] != cmd[:-1]) + 1, [n]])
    for a, b in zip(bounds[:-1], bounds[1:]):
        if not cmd[a] or cmd[a] == standing or b - a <= k:
            continue
        seg = s[a:b]
        level = np.lib.stride_tricks.sliding_window_view(seg[:-1], k).max(axis=1)  # max of the k steps before j
        drop = (seg[k:] < BLOCK_FRACTION * level) & (level > 2 * motion.idle_threshold)
        j = 0
        while True:
            hit = np.flatnonzero(drop[j:])
            if not len(hit):
                break
            j0 = j + int(hit[0])
            lvl = level[j0]
            back = np.flatnonzero(seg[j0 + k :] >= BLOCK_RECOVER * lvl)
            end = j0 + k + (int(back[0]) if len(back) else len(seg) - j0 - k)
            span = slice(a + j0 + k, a + end)
            same = out[span] == cmd[a]
            out[span] = np.where(same, standing, out[span])
            j = end - k + 1
            if j >= len(drop):
                break
    return out


def wheel_load(
    t_ns: np.ndarray, speed: np.ndarray, steady: np.ndarray, currents: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    """bool[n]: grid steps (``t_ns``) where the wheels carry a load they did not when they began to
    turn steadily: within each run of ``steady`` steps (wheels at a steady ``speed``; runs less
    than `LOAD_GAP_S` apart at about the same speed are one) of at least
    `LOAD_BASE_S` plus `LOAD_HOLD_S`, the currents' median over `LOAD_HOLD_S` differs from their
    median over the run's first `LOAD_BASE_S` by more than `LOAD_SIGMAS` noise floors
    (`_current_noise`) in some wheel. A pull, a push or an obstacle loads them while the speed
    controller holds the speed; a commanded move at a steady speed does not change their load."""
    from proprio_logs.fusion.filters import running_median

    n = len(t_ns)
    out = np.zeros(n, dtype=bool)
    ts = np.asarray(currents[0], dtype=np.int64)
    raw = np.asarray(currents[1], dtype=np.float64)
    if n < 3 or len(ts) < 8:
        return out
    sigma = _current_floors(t_ns, steady, ts, raw)
    period = float(np.median(np.diff(ts))) / 1e9
    hold = max(3, int(round(LOAD_HOLD_S / period)) | 1)
    med = np.column_stack([running_median(raw[:, k], hold) for k in range(raw.shape[1])])
    cur = _interp(t_ns, ts, med)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], steady.astype(np.int8), [0]])))
    runs: list[list[int]] = []
    for a, b in zip(edges[::2], edges[1::2]):
        if runs and (t_ns[a] - t_ns[runs[-1][1] - 1]) / 1e9 <= LOAD_GAP_S and _same_speed(speed, runs[-1][1] - 1, a):
            runs[-1][1] = int(b)  # a moment's dip in speed (a pull, a bump) does not start a new run
        else:
            runs.append([int(a), int(b)])
    for a, b in runs:
        t0 = int(t_ns[a])
        i0, i1 = np.searchsorted(ts, [t0, t0 + int(LOAD_BASE_S * 1e9)])
        if (t_ns[b - 1] - t0) / 1e9 < LOAD_BASE_S + LOAD_HOLD_S or i1 - i0 < 3:
            continue
        ref = np.median(raw[i0:i1], axis=0)
        z = np.abs(cur[a:b] - ref) / sigma
        after = t_ns[a:b] >= t0 + int((LOAD_BASE_S + LOAD_HOLD_S / 2) * 1e9)
        out[a:b] = after & np.isfinite(z).all(axis=1) & (z.max(axis=1) > LOAD_SIGMAS)
    return out


def _same_speed(speed: np.ndarray, i: int, j: int) -> bool:
    """Whether the wheels turn at grid rows i and j within a fifth of the same speed."""
    return bool(abs(speed[i] - speed[j]) <= 0.2 * max(speed[i], speed[j]))


LOAD_GAP_S = 0.5
"""Runs of steady steps this close, with similar currents, are one run (`wheel_load`)."""
LOAD_BASE_S = 1.0
"""The currents' reference: their median over the first second of steady driving ..."""
LOAD_HOLD_S = 0.5
"""... against their running median over half a second."""
LOAD_BEFORE_S = 2.5
"""How far before a deviation's reported start `load_onset` looks for the wheels' load to change
(a pull building up over 2 s is confirmed by the IMU up to ~1.5 s after it starts) ..."""
LOAD_AFTER_S = 1.5
"""... and after it (the velocity-level check dates a slip from the start of its window, which
can precede the pull)."""
LOAD_RAMPS_S = (0.0, 0.2, 0.5, 1.0, 1.5, 2.0)
"""Rise times of the load change fitted (0: a step; a pull that builds up: a ramp)."""
LOAD_SIGMAS = 3.0
"""The change of the wheels' load that dates a deviation, in noise floors of the currents ..."""
LOAD_CHI2 = 60.0
"""... explaining at least this much of the window's variance (sum of squares, noise floors^2)
beyond a constant: a chance fluctuation of 10 Hz currents over 4 s stays under ~25."""


def load_onset(
    t_ns: np.ndarray,
    current: np.ndarray,
    steady: np.ndarray,
    sigma: np.ndarray,
    start_ns: int,
    stop_ns: int,
    lo_ns: int,
) -> int | None:
    """Time (ns) where the wheels' load changed around a deviation reported at ``start_ns`` (ending
    at ``stop_ns``), searched from ``lo_ns`` (its command's start or the previous deviation's end)
    on; None when no clear change.

    Fitted on the current readings themselves (``t_ns`` int64[m], ``current`` float64[m, k] in
    noise floors ``sigma``; interpolated onto a faster grid, their noise would look independent
    twice over): a constant plus one change that rises linearly over one of `LOAD_RAMPS_S` (a step,
    or a pull that builds up) from an onset; the onset of the best fit counts if it explains
    `LOAD_CHI2` and changes the load by `LOAD_SIGMAS`. The window begins at the first ``steady``
    reading (wheels turning at a steady speed, `STEADY_RADS2`) so that a commanded speed-up is not
    taken for a load, and holds no gap (over 3 reading periods)."""
    ia = int(np.searchsorted(t_ns, max(lo_ns, start_ns - int(LOAD_BEFORE_S * 1e9))))
    ib = int(np.searchsorted(t_ns, min(stop_ns, start_ns + int(LOAD_AFTER_S * 1e9))))
    calm = np.flatnonzero(steady[ia:ib])
    if not len(calm):
        return None
    ia += int(calm[0])
    x, tt = current[ia:ib], (t_ns[ia:ib] - t_ns[ia]).astype(np.float64) / 1e9
    if len(x) < 8 or not np.isfinite(x).all():
        return None
    dt = np.diff(tt)
    if dt.max() > 3.0 * float(np.median(dt)):
        return None
    with np.errstate(over="ignore", invalid="ignore"):
        z = (x - x.mean(axis=0)) / sigma
    if not np.isfinite(z).all():
        return None
    onsets = tt[2:-2]
    best, best_gain, best_shift = None, 0.0, 0.0
    for ramp_s in LOAD_RAMPS_S:
        g = np.clip((tt[None, :] - onsets[:, None]) / max(ramp_s, 1e-9) + (ramp_s == 0.0), 0.0, 1.0)  # [onsets, m]
        g -= g.mean(axis=1, keepdims=True)
        gg = (g * g).sum(axis=1)
        proj = g @ z  # [onsets, k]
        gain = (proj**2).sum(axis=1) / np.maximum(gg, 1e-12)
        j = int(np.argmax(gain))
        if gain[j] > best_gain:
            best, best_gain = j + 2, float(gain[j])
            best_shift = float(np.linalg.norm(proj[j] / max(gg[j], 1e-12)))
    if best is None or best_gain < LOAD_CHI2 or best_shift < LOAD_SIGMAS:
        return None
    return int(t_ns[ia + best])


def _current_floors(t_ns: np.ndarray, steady: np.ndarray, ts: np.ndarray, raw: np.ndarray) -> np.ndarray:
    """float64[k]: each wheel current's noise floor (`_current_noise`) over the readings ``raw``
    [m, k] at ``ts`` that fall on ``steady`` grid steps (``t_ns``)."""
    at = steady[np.clip(np.searchsorted(t_ns, ts), 0, len(t_ns) - 1)]
    pair = at[1:] & at[:-1]
    return np.array([_current_noise(np.diff(raw[:, k]), pair, raw[:, k]) for k in range(raw.shape[1])])


def _current_noise(steps: np.ndarray, pair: np.ndarray, values: np.ndarray) -> float:
    """A wheel current's noise floor from its reading-to-reading changes ``steps`` (on the ``pair``
    rows): their robust spread over sqrt(2), at least one quantum of the sensor (its smallest
    non-zero change), so a quiet, quantised reading does not make every quantum a load change,
    and at least 1e-9 of its largest ``values`` (rounding)."""
    ok = steps[np.isfinite(steps)]
    nonzero = np.abs(ok[ok != 0.0])
    quantum = float(nonzero.min()) if len(nonzero) else 0.0
    big = values[np.isfinite(values)]
    scale = 1e-9 * float(np.abs(big).max()) if len(big) else 0.0
    return max(noise_floor(steps[:, None], pair, floor=1e-6) / math.sqrt(2.0), quantum, scale, 1e-6)


def dated_by_load(
    devs: list[Deviation],
    motion: BaseMotion,
    currents: tuple[np.ndarray, np.ndarray],
    commanded: tuple[str | None, ...],
    *,
    standing: str,
) -> list[Deviation]:
    """``devs`` (sorted) with each start moved to where the wheels' load changed (`load_onset`),
    for deviations from a motion command whose wheels turned steadily before; the others as they are.
    The currents go through a running median of 3 (one wild reading is no load); the noise floor
    of each wheel's current is the robust spread of its reading-to-reading changes over the
    recording's steady stretches (so a load change does not inflate it)."""
    t = motion.t_ns
    n = len(t)
    if n < 20 or not devs:
        return devs
    from proprio_logs.fusion.filters import running_median

    ts = np.asarray(currents[0], dtype=np.int64)
    raw = np.asarray(currents[1], dtype=np.float64)
    if len(ts) < 8:
        return devs
    cur = np.column_stack([running_median(raw[:, k], 3) for k in range(raw.shape[1])])  # one wild reading is no load
    steady_grid = motion.steady_steps()
    steady = steady_grid[np.clip(np.searchsorted(t, ts), 0, n - 1)]
    sigma = _current_floors(t, steady_grid, ts, raw)
    cmd = np.asarray(["" if c is None else c for c in commanded], dtype=object)
    changes = np.concatenate([[0], np.flatnonzero(cmd[1:] != cmd[:-1]) + 1])
    out: list[Deviation] = []
    prev_end = int(t[0])
    for d in devs:
        start = int(np.searchsorted(t, d.start_ns))
        if start >= n or not cmd[start] or cmd[start] == standing:
            out.append(d)
            prev_end = max(prev_end, d.end_ns)
            continue
        lo = max(int(t[changes[np.searchsorted(changes, start, side="right") - 1]]), prev_end)
        onset = load_onset(ts, cur, steady, sigma, d.start_ns, d.end_ns, lo)
        if onset is not None:
            k = min(int(np.searchsorted(t, onset)), n - 1)  # the first grid step from the onset
            if int(t[k]) < d.end_ns - 1e8:
                d = replace(d, start_ns=int(t[k]))
        out.append(d)
        prev_end = max(prev_end, d.end_ns)
    return out


def physical_predictions(
    pred: Predictions,
    motion: BaseMotion,
    *,
    standing: str = "standing",
    twist: dict[str, tuple[float, float, float]] | None = None,
) -> Predictions:
    """Pseudo-predictions from physics (`body_labels`), on the grid of ``pred`` with its commands.
    Steps without a physical signal, or whose label is not a class, are invalid."""
    n = len(pred)
    classes = pred.classes
    labels = body_labels(motion, standing=standing, twist=twist)
    if pred.commanded is not None:
        labels = side_motion(labels, motion, pred.commanded, twist=twist)
        labels = off_pattern(labels, motion, pred.commanded, twist=twist)
        labels = blocked_base(labels, motion, pred.commanded, standing=standing)
    valid = np.array([lab is not None and lab in classes for lab in labels], dtype=bool)
    proba = np.full((n, len(classes)), np.nan, dtype=np.float32)
    proba[valid] = 0.0
    idx = np.array([classes.index(lab) if v else 0 for lab, v in zip(labels, valid)], dtype=np.int64)
    proba[np.flatnonzero(valid), idx[valid]] = 1.0
    return Predictions(pred.t_ns, classes, proba, valid, pred.commanded, model="physical cross-check")


@dataclass(frozen=True)
class PhysicalCheck:
    """What the cross-check found: ``deviations``, the per-step physical labels as
    ``predictions`` (invalid where there is no signal) and the underlying ``motion``."""

    deviations: list[Deviation]
    predictions: Predictions
    motion: BaseMotion

    def confirms(self, d: Deviation, *, min_fraction: float = 0.5) -> bool:
        """Whether physics also sees the body do other than commanded over ``d``'s span (on at
        least ``min_fraction`` of the steps it has a signal for); True where it has none."""
        p = self.predictions
        inside = (p.t_ns >= d.start_ns) & (p.t_ns < d.end_ns) & p.valid
        if not inside.any():
            return True
        return bool((p.predicted[inside] != d.commanded).mean() >= min_fraction)


def physical_check(
    recording: Recording,
    profile: Profile,
    pred: Predictions,
    *,
    min_duration_s: float = 0.5,
) -> PhysicalCheck | None:
    """Run the cross-check on the grid of ``pred``; None where the robot has no wheels or the
    recording lacks wheel velocities or IMU orientation, or the profile's classes are no base
    motion with a rest class (nothing to check).

    The wheel streams come from ``recording`` (decoded with the labelled ones in one pass: see
    `wheel_sensors`, `proprio_logs.open_recording`); the file is never read again for them."""
    if (
        pred.commanded is None
        or not profile.motion_classes
        or profile.standing_class is None
        or wheel_joints(profile) is None
    ):
        return None  # no base-motion classes with a rest class: nothing for the wheels to confirm
    wheels = wheels_from(recording)
    if wheels is None:
        return None
    currents = wheel_currents(recording, profile)
    motion = base_motion(pred.t_ns, recording, wheels, currents=currents)
    if motion is None:
        return None
    phys = physical_predictions(pred, motion, standing=profile.standing_class, twist=profile.base_twist)
    devs = find_deviations(
        phys, min_duration_s=min_duration_s, standing=profile.standing_class, motion=profile.motion_classes
    )
    if currents is not None:
        devs = dated_by_load(devs, motion, currents, pred.commanded, standing=profile.standing_class)
    conf = pred.confidence
    out = []
    for d in devs:
        inside = (pred.t_ns >= d.start_ns) & (pred.t_ns < d.end_ns) & pred.valid
        c = float(np.nanmean(conf[inside])) if inside.any() else float("nan")
        out.append(replace(d, confidence=c))
    return PhysicalCheck(out, phys, motion)


def physical_deviations(
    recording: Recording,
    profile: Profile,
    pred: Predictions,
    *,
    min_duration_s: float = 0.5,
) -> list[Deviation] | None:
    """Deviations found by the physical cross-check (`physical_check`), or None where it cannot run.

    ``confidence`` of each is the classifier's mean confidence over its span."""
    check = physical_check(recording, profile, pred, min_duration_s=min_duration_s)
    return None if check is None else check.deviations
