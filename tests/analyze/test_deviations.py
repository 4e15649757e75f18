"""find_deviations on synthetic label sequences: lag, flicker, kinds, onsets, drop_deviations."""

from __future__ import annotations

import numpy as np
import polars as pl
import pytest

from proprio_logs.analyze.deviations import deviation_mask, drop_deviations, find_deviations, merge_deviations
from proprio_logs.types import Deviation, FusedFrame

from ._synth import at, make_predictions


def test_transition_lag_alone_is_not_reported() -> None:
    # every move starts 0.2 s late and stops 0.3 s late: typical lag, no deviation
    cmd = [("standing", 2.5), ("forward", 5), ("standing", 2.5), ("rotate_cw", 4), ("standing", 2.5)]
    pr = [("standing", 2.7), ("forward", 5.1), ("standing", 2.1), ("rotate_cw", 4.3), ("standing", 2.3)]
    assert find_deviations(make_predictions(cmd, pr)) == []


def test_blur_a_little_longer_than_min_duration_inside_the_guard_is_not_reported() -> None:
    cmd = [("standing", 3), ("forward", 5), ("standing", 3)]
    pr = [("standing", 3.6), ("forward", 4.4), ("standing", 3)]  # 0.6 s late, 0.5 s of it in the guard
    assert find_deviations(make_predictions(cmd, pr)) == []


def test_move_ending_early_before_the_next_annotation_is_not_reported() -> None:
    # the body decelerates to a stop 0.7 s before the control annotates "standing"
    cmd = [("standing", 3), ("left", 6), ("standing", 3)]
    pr = [("standing", 3.2), ("left", 5.1), ("standing", 3.7)]
    assert find_deviations(make_predictions(cmd, pr)) == []
    # but a stop 1.2 s early is a stall
    pr = [("standing", 3.2), ("left", 4.6), ("standing", 4.2)]
    (d,) = find_deviations(make_predictions(cmd, pr))
    assert (d.kind, d.start_ns) == ("stalled", at(7.8))


def test_two_second_drag_is_reported_with_onset_and_kind() -> None:
    # the thesis experiment: forward, half-way dragged backwards for 2 s, then standing
    cmd = [("standing", 5), ("forward", 8), ("standing", 5)]
    pr = [("standing", 5.2), ("forward", 3.8), ("backward", 1.2), ("left", 0.8), ("forward", 2.1),
          ("standing", 4.9)]
    devs = find_deviations(make_predictions(cmd, pr))
    assert len(devs) == 1
    d = devs[0]
    assert d.start_ns == at(9.0) and d.end_ns == at(11.0)
    assert d.commanded == "forward" and d.observed == "backward"
    assert d.kind == "interference"
    assert d.observed_sequence == ("backward", "left")
    assert d.confidence == pytest.approx(0.9)
    assert d.duration_s == pytest.approx(2.0)


def test_flickers_inside_a_segment_are_tolerated() -> None:
    cmd = [("standing", 3), ("forward", 8)]
    pr = [("standing", 3.2), ("forward", 2.8), ("backward", 0.6), ("forward", 0.2), ("backward", 0.7),
          ("forward", 0.1), ("backward", 0.6), ("forward", 2.8)]
    devs = find_deviations(make_predictions(cmd, pr))
    assert [(d.start_ns, d.end_ns) for d in devs] == [(at(6.0), at(8.2))]
    assert devs[0].observed_sequence == ("backward",)


def test_long_agreement_splits_segments() -> None:
    cmd = [("forward", 10)]
    pr = [("forward", 1), ("backward", 1), ("forward", 2), ("left", 1), ("forward", 5)]
    devs = find_deviations(make_predictions(cmd, pr))
    assert [(d.start_ns, d.observed) for d in devs] == [(at(1), "backward"), (at(4), "left")]


def test_short_disagreement_below_min_duration_is_not_reported() -> None:
    cmd = [("standing", 10)]
    pr = [("standing", 4), ("left", 0.4), ("standing", 5.6)]
    assert find_deviations(make_predictions(cmd, pr)) == []
    assert len(find_deviations(make_predictions(cmd, pr), min_duration_s=0.3)) == 1


def test_motion_while_commanded_to_stand_is_interference() -> None:
    cmd = [("standing", 10)]
    pr = [("standing", 4), ("rotate_ccw", 2), ("standing", 4)]
    (d,) = find_deviations(make_predictions(cmd, pr))
    assert (d.kind, d.commanded, d.observed, d.start_ns) == ("interference", "standing", "rotate_ccw", at(4))


def test_ignored_command_is_reported_from_the_command_on() -> None:
    cmd = [("standing", 2.5), ("right", 6), ("standing", 2.5)]
    pr = [("standing", 11)]
    (d,) = find_deviations(make_predictions(cmd, pr))
    assert (d.kind, d.commanded, d.observed) == ("ignored-command", "right", "standing")
    assert d.start_ns == at(2.5) and d.end_ns == at(8.5)


def test_move_that_stops_early_is_stalled() -> None:
    cmd = [("standing", 2.5), ("forward", 6), ("standing", 2.5)]
    pr = [("standing", 2.7), ("forward", 2.3), ("standing", 6)]  # collision at 5.0 s
    (d,) = find_deviations(make_predictions(cmd, pr))
    assert (d.kind, d.start_ns, d.end_ns) == ("stalled", at(5.0), at(8.5))


def test_segments_do_not_span_a_command_change() -> None:
    cmd = [("forward", 5), ("standing", 5)]
    pr = [("forward", 3), ("backward", 4), ("standing", 3)]
    devs = find_deviations(make_predictions(cmd, pr))
    assert [(d.commanded, d.start_ns, d.end_ns, d.kind) for d in devs] == [
        ("forward", at(3), at(5), "interference"),
        ("standing", at(5), at(7), "interference"),
    ]


def test_invalid_steps_are_neither_agreement_nor_disagreement() -> None:
    cmd = [("standing", 10)]
    pr = [("standing", 10)]
    # a 3 s sensor gap predicts unknown: no deviation is invented there
    p = make_predictions(cmd, pr, invalid=tuple(range(30, 60)))
    assert (p.predicted[30:60] == "unknown").all()
    assert find_deviations(p) == []


def test_without_annotations_nothing_is_reported() -> None:
    p = make_predictions([("standing", 3)], [("forward", 3)])
    from dataclasses import replace

    assert find_deviations(replace(p, commanded=None)) == []
    assert find_deviations(replace(p, commanded=(None,) * len(p))) == []


def test_merge_keeps_primary_and_non_overlapping_secondary_and_mask() -> None:
    phys = [Deviation(at(2), at(4), "forward", "backward", 0.8, "interference")]
    cls = [Deviation(at(1), at(3), "forward", "left", 0.5, "interference"),
           Deviation(at(6), at(7), "standing", "left", 0.5, "interference")]
    m = merge_deviations(phys, cls)
    assert [(d.start_ns, d.end_ns, d.observed) for d in m] == [(at(2), at(4), "backward"), (at(6), at(7), "left")]
    t = np.array([at(0), at(2), at(3.9), at(4), at(6.5)])
    assert deviation_mask(t, m).tolist() == [False, True, True, False, True]


def test_drop_deviations_marks_rows_invalid_and_unannotated() -> None:
    t = np.array([at(i / 10) for i in range(50)], dtype=np.int64)
    df = pl.DataFrame({
        "t_ns": t, "a": np.linspace(0, 1, 50), "valid": [True] * 50, "commanded": ["forward"] * 50,
        "near_transition": [False] * 50,
    })
    frame = FusedFrame(df=df, attributes=("a",), rate_hz=10.0, profile_name="pepper", profile_hash="x")
    out = drop_deviations(frame, [Deviation(at(1), at(2), "forward", "backward", 0.9, "interference")])
    assert out.df.columns == frame.df.columns and out.df.height == 50
    assert out.valid.tolist() == [True] * 10 + [False] * 10 + [True] * 30
    assert out.df["commanded"].null_count() == 10
    assert out.df["a"].to_list() == frame.df["a"].to_list()
