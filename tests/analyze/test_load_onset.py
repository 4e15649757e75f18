"""Dating a deviation by the wheels' load: a step or a ramp in the currents gives the onset, noise
alone gives none, and only the start of a deviation moves."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from proprio_logs.analyze.physical import BaseMotion, dated_by_load, load_onset
from proprio_logs.types import Deviation

T = np.arange(300, dtype=np.int64) * 100_000_000  # 10 Hz readings
S = 100_000_000


def _onset(start: int, stop: int, lo: int, cur: np.ndarray, steady: np.ndarray) -> int | None:
    """`load_onset` on 10 Hz readings, in reading indices."""
    n = len(cur)
    got = load_onset(T[:n], cur, steady, np.full(3, 0.3), int(T[start]), int(T[stop]), int(T[lo]))
    return None if got is None else int(got // S)


def _currents(n: int, onset: int | None, rise: int, shift: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    cur = np.array([1.4, 0.0, -1.4]) + rng.normal(0.0, 0.3, (n, 3))
    if onset is not None:
        ramp = np.clip((np.arange(n) - onset) / max(rise, 1e-9) + (rise == 0), 0.0, 1.0)
        cur += ramp[:, None] * np.array([shift, 0.0, -shift])
    return cur


@pytest.mark.parametrize("rise", [0, 5, 15])
def test_a_step_or_a_ramp_in_the_load_dates_the_deviation(rise: int) -> None:
    """A pull that loads the wheels at step 60, reported by the IMU at 75 (a ramp: later still)."""
    n = 140
    cur = _currents(n, 60, rise, 1.0)
    steady = np.ones(n, dtype=bool)
    got = _onset(75 + rise // 2, 130, 0, cur, steady)
    assert got is not None and abs(got - 60) <= 3  # 0.3 s, in noise of a third of the change


def test_a_deviation_dated_early_moves_later() -> None:
    """The velocity-level check dates a slip from the start of its window, before the pull."""
    n = 140
    cur = _currents(n, 70, 0, 1.2, seed=1)
    got = _onset(62, 130, 0, cur, np.ones(n, dtype=bool))
    assert got is not None and abs(got - 70) <= 3


@pytest.mark.parametrize("seed", range(5))
def test_noise_or_a_small_drift_dates_nothing(seed: int) -> None:
    n = 140
    assert _onset(75, 130, 0, _currents(n, None, 0, 0.0, seed), np.ones(n, dtype=bool)) is None
    small = _currents(n, 60, 0, 0.25, seed)  # under a noise floor: no change to date by
    assert _onset(75, 130, 0, small, np.ones(n, dtype=bool)) is None


def test_the_speed_up_before_steady_driving_is_not_a_load() -> None:
    """The currents of a commanded speed-up (high until the wheels turn steadily) are skipped."""
    n = 140
    cur = _currents(n, None, 0, 0.0, seed=2)
    cur[:40] += np.array([2.0, 0.0, -2.0])
    steady = np.arange(n) >= 40
    assert _onset(60, 130, 0, cur, steady) is None


def _motion(n: int) -> BaseMotion:
    t = np.arange(n, dtype=np.int64) * 100_000_000
    speed = np.where(np.arange(n) >= 10, 6.4, 0.0)
    return BaseMotion(t, speed, 0.3, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((3, 3)))


def test_only_deviations_of_a_motion_command_move_and_only_their_start() -> None:
    n = 200
    motion = _motion(n)
    cur = _currents(n, 80, 5, 1.0, seed=3)
    cmd = tuple("standing" if i < 10 or i >= 150 else "forward" for i in range(n))
    ns = lambda i: int(motion.t_ns[i])  # noqa: E731
    drag = Deviation(ns(95), ns(140), "forward", "backward", 0.9, "interference")
    rest = Deviation(ns(160), ns(190), "standing", "forward", 0.9, "interference")
    out = dated_by_load([drag, rest], motion, (motion.t_ns, cur), cmd, standing="standing")
    assert abs(out[0].start_ns - ns(80)) <= 200_000_000
    assert out[0].end_ns == drag.end_ns and out[0].observed == "backward"
    assert out[1] == rest
    quiet = _currents(n, None, 0, 0.0, seed=3)
    assert dated_by_load([drag], motion, (motion.t_ns, quiet), cmd, standing="standing") == [drag]


def test_a_quiet_quantised_current_does_not_date_by_one_quantum() -> None:
    """A sensor that reads 1.40 A, now and then 1.41 A: no load change, the noise is its quantum."""
    n = 200
    motion = _motion(n)
    rng = np.random.default_rng(4)
    cur = np.tile([1.40, 0.0, -1.40], (n, 1))
    cur[rng.random(n) < 0.05, 0] += 0.01
    cur[120:, 2] -= 0.01  # one quantum, for good
    cmd = tuple("standing" if i < 10 else "forward" for i in range(n))
    drag = Deviation(int(motion.t_ns[130]), int(motion.t_ns[190]), "forward", "backward", 0.9, "interference")
    assert dated_by_load([drag], motion, (motion.t_ns, cur), cmd, standing="standing") == [drag]


def test_one_wild_reading_or_a_gap_dates_nothing() -> None:
    n = 200
    motion = _motion(n)
    cmd = tuple("standing" if i < 10 else "forward" for i in range(n))
    drag = Deviation(int(motion.t_ns[130]), int(motion.t_ns[190]), "forward", "backward", 0.9, "interference")
    spike = _currents(n, None, 0, 0.0, seed=5)
    spike[110] = [1e6, 0.0, -1e6]
    assert dated_by_load([drag], motion, (motion.t_ns, spike), cmd, standing="standing") == [drag]
    gap = _currents(n, 120, 0, 1.0, seed=5)
    keep = (np.arange(n) < 115) | (np.arange(n) >= 125)  # the change falls in a 1 s gap of the readings
    assert dated_by_load([drag], motion, (motion.t_ns[keep], gap[keep]), cmd, standing="standing") == [drag]
    held = dated_by_load([drag], motion, (motion.t_ns, gap), cmd, standing="standing")
    assert abs(held[0].start_ns - int(motion.t_ns[120])) <= 300_000_000  # the same change, read through


def test_wheel_load_marks_a_new_load_within_one_run_of_steady_driving() -> None:
    """Against the currents of the run's first second: a step after 6 s is a load; a moment's dip
    of the speed (a pull, a bump) does not start a new run and a new reference."""
    from proprio_logs.analyze.physical import wheel_load

    n = 200
    t = np.arange(n, dtype=np.int64) * S
    speed = np.where(np.arange(n) >= 10, 6.0, 0.0)
    steady = np.arange(n) >= 20
    steady[80:82] = False  # the speed dips for 0.2 s as the load comes
    cur = _currents(n, 80, 3, 1.2, seed=6)
    loaded = wheel_load(t, speed, steady, (t, cur))
    assert not loaded[:78].any() and loaded[90:].mean() > 0.9
    assert not wheel_load(t, speed, steady, (t, _currents(n, None, 0, 0.0, seed=6))).any()


def test_a_loaded_pull_counts_from_fewer_noise_floors_along_the_wheels_only() -> None:
    """A velocity disagreement of ~12 noise floors is a slip where the wheels carry a load and it
    lies along their motion; sideways, or without the load, it is not."""
    from proprio_logs.analyze.physical import VELOCITY_SIGMAS, VELOCITY_SIGMAS_LOADED, _velocity_slip

    rng = np.random.default_rng(7)
    tt = np.arange(0.0, 60.0, 0.1)
    lin = rng.normal(0.0, 0.04, (len(tt), 2))
    floor = 0.04 * np.sqrt(10) * 0.1  # the spread of a 1 s velocity change of that noise
    pull = (tt >= 30.0) & (tt < 31.0)
    v_wheel = np.tile([0.4, 0.0], (len(tt), 1))
    loaded = tt >= 29.5
    quiet = np.ones(len(tt), dtype=bool)
    size = 0.5 * (VELOCITY_SIGMAS + VELOCITY_SIGMAS_LOADED) * floor  # between the two thresholds
    for axis, found in ((0, True), (1, False)):
        x = lin.copy()
        x[pull, axis] -= size
        hit = _velocity_slip(x, v_wheel, tt, quiet, 10, loaded)
        assert hit[(tt >= 30.5) & (tt < 31.5)].any() == found
        assert not _velocity_slip(x, v_wheel, tt, quiet, 10)[(tt >= 29.0)].any()


def test_typical_speed_is_the_cruise_not_a_push_of_a_short_recording() -> None:
    """19 s: rest, 8 s of cruise at 0.35 m/s of which 2.7 s pushed to 0.6 m/s, rest: the typical
    moving speed that normalises the labels is the cruise (the 95th percentile was the push)."""
    from proprio_logs.analyze.physical import _normalisers

    v = np.zeros((190, 3))
    v[50:130, 0] = 0.35
    v[80:107, :2] = [0.35, 0.5]
    vn, wn = _normalisers(v)
    assert vn == pytest.approx(0.35) and wn == 0.2


def test_a_push_over_most_of_a_short_move_is_still_sideways() -> None:
    """A push for 60% of the only forward move: the sideways share and the noise floor come from
    the straighter steps and from step-to-step jitter, so the push does not set its own bar."""
    from proprio_logs.analyze.physical import side_motion

    rng = np.random.default_rng(8)
    n = 190
    t = np.arange(n, dtype=np.int64) * S
    wheel = np.zeros((n, 3))
    wheel[50:130, 0] = 0.4 + rng.normal(0.0, 0.005, 80)
    wheel[50:130, 1] = 0.02 * wheel[50:130, 0]  # the wheel map's own sideways share
    wheel[82:130, 1] += 0.3  # pushed to the left
    motion = BaseMotion(t, np.where(wheel[:, 0] > 0, 6.0, 0.0), 0.3, np.zeros((n, 3)), wheel, np.zeros((3, 3)))
    cmd = tuple("forward" if 50 <= i < 130 else "standing" for i in range(n))
    labels = np.array(cmd, dtype=object)
    out = side_motion(labels, motion, cmd)
    assert (out[85:128] == "left").all() and (out[52:80] == "forward").all()


def test_wheels_off_their_pattern_are_a_push_the_map_cannot_see() -> None:
    """Only forward driving: the fitted map is blind sideways (here: zero lateral odometry), but the
    back wheel turning off the forward pattern while the IMU slips left is a push to the left."""
    from proprio_logs.analyze.physical import off_pattern

    rng = np.random.default_rng(9)
    n = 190
    t = np.arange(n, dtype=np.int64) * S
    wheels = np.zeros((n, 3))
    wheels[50:130] = [4.5, 0.0, -4.5] + rng.normal(0.0, 0.03, (80, 3))
    straight = wheels.copy()
    wheels[85:120, 1] += 2.5  # the back wheel gives way to the push
    residual = np.zeros((n, 3))
    residual[85:120, 1] = 0.25  # the IMU: the body slips to its left
    body = np.zeros((n, 3))
    body[50:130, 0] = 0.35
    motion = BaseMotion(t, np.linalg.norm(wheels, axis=1), 0.3, residual, body + residual, np.zeros((3, 3)), wheels)
    cmd = tuple("forward" if 50 <= i < 130 else "standing" for i in range(n))
    labels = np.array(cmd, dtype=object)
    out = off_pattern(labels, motion, cmd)
    assert (out[86:119] == "left").all() and (out[52:84] == "forward").all() and (out[122:130] == "forward").all()
    quiet = replace(motion, residual=np.zeros((n, 3)))  # no slip to give the way: nothing changes
    assert (off_pattern(labels, quiet, cmd) == labels).all()
    assert (off_pattern(labels, replace(motion, wheels=straight), cmd) == labels).all()  # the IMU alone: no
