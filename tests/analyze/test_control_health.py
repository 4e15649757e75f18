"""diff-control reports the classifier's own disagreement beside the confirmed deviations."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from proprio_logs.analyze import classifier_health, find_deviations
from proprio_logs.api import diff_control_file
from proprio_logs.cli import app

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_script.mcap"


def _lost(res):
    """The same recording as a lost model sees it: every probability row shifted to the next class."""
    lab = res.label
    pred = replace(lab.predictions, proba=np.roll(lab.predictions.proba, 1, axis=1))
    cls = find_deviations(pred, standing=lab.profile.standing_class, frame=lab.frame)
    return replace(res, label=replace(lab, predictions=pred), classifier=cls, deviations=[])


def test_health_of_a_good_and_a_lost_model() -> None:
    res = diff_control_file(SAMPLE)
    h = res.health
    assert h.physical and h.annotated_steps > 3000
    assert h.rate is not None and h.rate < 0.02  # the shipped model on its own simulator
    assert h.disagreeing_steps == round(h.rate * h.annotated_steps)
    lost = classifier_health(_lost(res))  # the physical check reports nothing, yet the model is lost
    assert lost.rate > 0.9 and lost.segments > 10 and lost.reported == 0
    msg = lost.message()
    assert "\n" not in msg and f"{100 * lost.rate:.1f}% of {lost.annotated_steps} annotated steps" in msg
    assert f"{lost.segments} segment(s)" in msg and "0 of them in a reported deviation" in msg


def test_cli_prints_the_classifier_rate() -> None:
    r = CliRunner().invoke(app, ["diff-control", str(SAMPLE)])
    assert r.exit_code in (0, 1), r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("classifier alone:")]
    assert len(lines) == 1 and "annotated steps" in lines[0] and "reported deviation" in lines[0]
    r = CliRunner().invoke(app, ["diff-control", str(SAMPLE), "--no-physical"])
    line = next(ln for ln in r.output.splitlines() if ln.startswith("classifier alone:"))
    assert "reported deviation" not in line
