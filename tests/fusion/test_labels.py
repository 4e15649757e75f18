"""Commanded label per step, transition marks, command-to-motion lag."""

from __future__ import annotations

import numpy as np

from proprio_logs.fusion import fuse
from proprio_logs.fusion.labels import change_times, labels_on_grid, near_transition
from proprio_logs.fusion.lag import estimate_lag
from proprio_logs.profiles import parse_profile
from proprio_logs.types import Annotations, Recording, RecordingMeta, Stream

S = 10**9
ANN = Annotations(np.array([2 * S, 5 * S, 6 * S, 9 * S]), ("standing", "forward", "forward", "left"))


def test_labels_are_a_step_function_none_before_the_first() -> None:
    t = np.array([0, 2 * S - 1, 2 * S, 4 * S, 5 * S, 8 * S, 9 * S, 20 * S])
    assert labels_on_grid(ANN, t).tolist() == [None, None, "standing", "standing", "forward", "forward", "left", "left"]
    assert labels_on_grid(Annotations.empty(), t).tolist() == [None] * 8


def test_near_transition_marks_steps_within_trim_of_a_change() -> None:
    assert change_times(ANN).tolist() == [2 * S, 5 * S, 9 * S]  # the repeated "forward" is no change
    t = np.arange(0, 11 * S, S // 10)
    m = near_transition(ANN, t, 0.5)
    ts = t / S
    expect = np.zeros(len(t), dtype=bool)
    for c in (2, 5, 9):
        expect |= np.abs(ts - c) <= 0.5 + 1e-9
    np.testing.assert_array_equal(m, expect)
    assert m.sum() == 33
    assert not near_transition(Annotations.empty(), t, 0.5).any()


def test_lag_is_the_median_motion_onset_after_changes() -> None:
    rate = 10
    t = np.arange(0, 60 * S, S // rate)
    ts = t / S
    changes = np.array([5.0, 15.0, 25.0, 35.0, 45.0])
    delay = np.array([0.30, 0.25, 0.35, 0.30, 0.32])
    x = np.zeros((len(t), 3))
    rng = np.random.default_rng(0)
    for c, d, k in zip(changes, delay, range(5)):
        x[:, k % 3] += np.clip(ts - (c + d), 0.0, 4.0) * 0.5  # moving from onset on, for 4 s
    x += rng.normal(0, 1e-4, x.shape)
    ann = Annotations((changes * S).astype(np.int64), ("forward", "standing") * 2 + ("forward",))
    lag = estimate_lag(t, x, ann)
    assert lag is not None and abs(lag - 0.30) < 0.06
    assert estimate_lag(t, np.zeros((len(t), 3)), ann) is None  # no motion, no estimate


def test_fused_frame_carries_labels_and_lag() -> None:
    p = parse_profile({"name": "one", "rate_hz": 10, "classes": ["standing", "forward"],
                       "sensors": [{"name": "f", "kind": "fields", "topic": "/f", "paths": ["x"]}]})
    t = np.arange(0, 30 * S, S // 50, dtype=np.int64)
    ts = t / S
    x = np.where(ts >= 10.2, (ts - 10.2) * 0.5, 0.0) + np.where(ts >= 20.2, -(ts - 20.2) * 0.5, 0.0)
    ann = Annotations(np.array([1 * S, 10 * S, 20 * S]), ("standing", "forward", "standing"))
    rec = Recording({"f": Stream("f", "/f", "t", t, x[:, None], ("x",))}, ann, RecordingMeta(
        path=__import__("pathlib").Path("x.mcap"), format="t"))
    f = fuse(rec, p, trim_s=0.3)
    cmd = f.df["commanded"].to_list()
    assert cmd[:10] == [None] * 10 and cmd[10] == "standing" and cmd[100] == "forward" and cmd[-1] == "standing"
    near = f.df["near_transition"].to_numpy()
    assert near.sum() == 3 * 7
    assert f.lag_s is not None and abs(f.lag_s - 0.2) < 0.06
