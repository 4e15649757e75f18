"""Out-of-distribution score of the network's penultimate features (`ood.FeatureStats`).

Calibration (printed by tools/ood_calibration.py on the shipped default): its held-out
recordings, of today's corner and randomised, do not warn; recordings with a randomised factor
beyond the training range do. Here: synthetic features, the shipped model's own statistics and
graph output, and one simulated recording per side of the range.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.learn.inference import load_model
from proprio_logs.learn.ood import FEATURE_MARGIN, FEATURE_WARN_SHARE, WARN_SHARE, FeatureStats, TrainingStats

ROOT = Path(__file__).resolve().parents[2]
PEPPER = ROOT / "models" / "pepper.onnx"
SAMPLE = ROOT / "sample_logs" / "pepper_script.mcap"


def _blobs(rng: np.random.Generator, n: int, shift: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    y = rng.integers(0, 3, n)
    centres = np.array([[0.0] * 8, [5.0] + [0.0] * 7, [0.0, 5.0] + [0.0] * 6])
    return centres[y] + rng.normal(0, 1, (n, 8)) + shift, y


def test_held_out_draws_pass_and_shifted_ones_are_flagged() -> None:
    rng = np.random.default_rng(0)
    f, y = _blobs(rng, 5000)
    y[:50] = -1  # steps without a class count for the calibration, not for the class means
    st = FeatureStats.fit([(f[:2500], y[:2500]), (f[2500:], y[2500:])], n_classes=4)  # class 3 never seen
    assert np.isnan(st.means[3]).all() and st.threshold == pytest.approx(FEATURE_MARGIN * st.calibration["p999"])
    held, _ = _blobs(rng, 2000)
    s = st.score(held)
    assert s.share < 0.005 and not s.attributes_flagged
    far, _ = _blobs(rng, 2000, shift=3.0)
    s = st.score(far)
    assert s.share > 0.5 and s.attributes_flagged
    with_nan = np.vstack([held[:10], np.full((5, 8), np.nan)])
    s = st.score(with_nan)
    assert s.n_windows == 10 and np.isnan(s.per_step[10:]).all()
    one_far = held[:200].copy()
    one_far[100] = [0.0, -4.0] + [0.0] * 6  # a lone far window is noise: smoothed over SMOOTH_STEPS, no step passes
    assert st.threshold < st.distance(one_far[100:101])[0] < 2 * st.threshold and st.score(one_far).share == 0.0


def test_round_trip_in_training_statistics() -> None:
    m = load_model(PEPPER)
    assert m.stats is not None and m.stats.penultimate is not None
    again = TrainingStats.from_json(m.stats.to_json())
    assert again.penultimate is not None
    np.testing.assert_array_equal(again.penultimate.precision, m.stats.penultimate.precision)
    np.testing.assert_array_equal(np.isnan(again.penultimate.means), np.isnan(m.stats.penultimate.means))
    d = json.loads(m.stats.to_json())
    assert TrainingStats.from_json(json.dumps({k: v for k, v in d.items() if k != "penultimate"})).penultimate is None
    assert again.penultimate.warn_share == m.stats.penultimate.warn_share
    older = {k: v for k, v in d["penultimate"].items() if k != "warn_share"}  # models shipped before it was stored
    assert FeatureStats.from_dict(older).warn_share == FEATURE_WARN_SHARE < m.stats.warn_share


def test_features_warn_at_their_own_share() -> None:
    """A few percent of steps beyond the features' threshold (above the training's 99.9% quantile)
    flags a recording, where the attributes' share is larger."""
    rng = np.random.default_rng(3)
    st = FeatureStats.fit([(rng.normal(0.0, 1.0, (4000, 4)), np.zeros(4000, np.int64))], 1)
    x = rng.normal(0.0, 1.0, (1000, 4))
    assert not st.score(x).flagged
    x[:60] += 8.0  # 6% of the steps, far out
    s = st.score(x)
    assert FEATURE_WARN_SHARE < s.share < WARN_SHARE and s.flagged
    assert not st.score(x, warn_share=WARN_SHARE).flagged


def test_shipped_default_exports_features_per_step() -> None:
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording

    m = load_model(PEPPER)
    frame = fuse(open_recording(SAMPLE, m.profile), m.profile)
    feats = m.features(frame)
    pred = m.predict(frame)
    assert feats is not None and feats.shape == (len(frame), m.stats.penultimate.precision.shape[0])
    assert np.array_equal(~np.isnan(feats).any(axis=1), pred.valid & ~pred.edge)  # whole windows only
    score = m.ood(frame)
    assert score.features is not None and not score.flagged and score.features.share < 0.01
    rel = score.relative
    assert np.nanmax(rel) < 1.0 and np.array_equal(np.isnan(rel), ~(pred.valid & ~pred.edge))


@pytest.mark.slow
@pytest.mark.parametrize("factor, value", [("lean_scale", 2.0), ("current_gain", 2.0)])
def test_factor_beyond_the_training_range_warns_by_features(tmp_path: Path, factor: str, value: float) -> None:
    """Hip lean or current gain at twice their range's top (`DOMAIN_RANGES`): every attribute stays
    within its training range, but the network's features leave theirs; the same unit and seed
    at today's value are silent."""
    sim = pytest.importorskip("proprio_logs.sim")
    from proprio_logs.fusion import fuse
    from proprio_logs.ingest import open_recording
    from proprio_logs.sim.params import Realism, draw_domain

    m = load_model(PEPPER)
    scores = {}
    for name, v in (("inside", 1.0), ("beyond", value)):
        dom = draw_domain("pepper", 950, np.random.default_rng(1), {factor: (v, v)})
        res = sim.simulate("pepper", "script", 9500, tmp_path / f"{name}.mcap", realism=Realism(unit=950, domain=dom))
        scores[name] = m.ood(fuse(open_recording(res.path, m.profile), m.profile))
    assert not scores["inside"].flagged and scores["inside"].features.share < 0.05
    beyond = scores["beyond"]
    assert beyond.flagged and not beyond.attributes_flagged and beyond.features.attributes_flagged
    assert "network" in beyond.message() and "proprio-logs train" in beyond.message()


def test_training_stores_feature_statistics_for_tcns(trained, tmp_path: Path) -> None:
    from proprio_logs.learn.artifact import save_model

    assert trained["lstm-ref"].stats.penultimate is None  # no exported features: attributes only
    res = trained["tcn"]
    pen = res.stats.penultimate
    assert pen is not None and pen.means.shape[0] == len(res.metadata.classes)
    m = load_model(save_model(res.model, res.metadata, tmp_path / "m.onnx", res.stats))
    assert m.stats.penultimate is not None and m.stats.penultimate.threshold == pen.threshold


def test_a_drag_the_physics_explains_does_not_warn() -> None:
    """The interference sample: the drag is unlike any training window (the features say so), but
    the physical check explains it, so neither label nor diff-control says to retrain."""
    from proprio_logs.api import diff_control_file, label_file

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    checked = label_file(sample)
    assert checked.check is not None and checked.check.deviations
    raw = load_model(PEPPER).ood(checked.label.frame)
    assert raw.flagged and not raw.attributes_flagged  # the drag alone, seen by the features
    assert not checked.label.ood.flagged
    assert not any("unlike the model's training data" in w for w in checked.label.warnings)
    assert not diff_control_file(sample).label.ood.flagged
