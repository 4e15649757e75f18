"""Where a profile's wheels are and how their streams are read; small geometry helpers.

Wheels are the joint names containing "wheel" (`wheel_joints`); their velocities come out of the
labelling pass over the recording (`wheel_sensors`), never a second read of the file.
"""

from __future__ import annotations

import math

import numpy as np

from proprio_logs.profiles import JointStateSensor, Profile
from proprio_logs.types import Recording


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
    labelled streams, into `Recording.extras` (`proprio_logs.ingest.open_recording(..., extra_sensors=)`);
    empty for a base without wheels.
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
        s = recording.extras.get(name, recording.streams.get(name))  # read beside the profile's sensors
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


def rotate_into_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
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


def on_grid(t: np.ndarray, ts: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Readings ``v`` [m, k] at ``ts`` linearly interpolated at ``t`` (NaN outside their span)."""
    x = t.astype(np.float64)
    xs = ts.astype(np.float64)
    return np.stack([np.interp(x, xs, v[:, k], left=np.nan, right=np.nan) for k in range(v.shape[1])], 1)
