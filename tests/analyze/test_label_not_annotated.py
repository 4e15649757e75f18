"""One rule: an annotation that is no class means "not annotated" for label, diff-control and evaluate."""

from __future__ import annotations

import numpy as np

from proprio_logs.analyze.deviations import find_deviations
from proprio_logs.analyze.label import summarize
from proprio_logs.learn.evaluate import evaluate_predictions

from ._synth import make_predictions


def test_label_summary_leaves_out_and_reports_other_annotations():
    # 10 s standing (agrees), 4 s 'walking' (no class; predicted forward), 6 s forward (agrees)
    p = make_predictions([("standing", 10), ("walking", 4), ("forward", 6)], [("standing", 10), ("forward", 10)])
    s = summarize(p)
    assert s.agreement == 1.0 and s.annotated_steps == 160
    assert s.other_annotations_s == {"walking": 4.0}


def test_other_annotations_are_never_deviations():
    p = make_predictions([("standing", 10), ("sit_down", 5), ("standing", 5)], [("standing", 20)])
    assert find_deviations(p) == []
    q = make_predictions([("standing", 10), ("forward", 5), ("standing", 5)], [("standing", 20)])
    assert [d.commanded for d in find_deviations(q)] == ["forward"]  # the same run with a class is one


def test_evaluate_scores_the_steps_label_scores():
    p = make_predictions([("standing", 8), ("walking", 4), ("forward", 4), ("left", 4)],
                         [("standing", 6), ("left", 6), ("forward", 8)], invalid=(3, 4))
    ev = evaluate_predictions([p], [np.zeros(len(p), bool)])
    s = summarize(p)
    assert ev.all.accuracy == s.agreement and ev.all.n == s.annotated_steps
    assert ev.other_annotations_s == s.other_annotations_s == {"walking": 4.0}
