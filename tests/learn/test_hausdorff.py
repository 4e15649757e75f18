"""Nearest class centroid under the Hausdorff distance (method, experiment 1)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import directed_hausdorff

from proprio_logs.errors import ModelError
from proprio_logs.learn.hausdorff import HausdorffNN, hausdorff, resample, segments


def test_distance_matches_scipy():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(17, 4)), rng.normal(size=(9, 4)) + 0.5
    ref = max(directed_hausdorff(a, b)[0], directed_hausdorff(b, a)[0])
    assert hausdorff(a, b) == pytest.approx(ref, rel=1e-9)
    assert hausdorff(a, a) == pytest.approx(0.0, abs=1e-6)


def test_resample_keeps_ends_and_linear_shape():
    s = np.stack([np.linspace(0, 1, 5), np.linspace(2, 4, 5)], axis=1)
    r = resample(s, 9)
    np.testing.assert_allclose(r[:, 0], np.linspace(0, 1, 9))
    np.testing.assert_allclose(r[:, 1], np.linspace(2, 4, 9))


def test_motions_of_unequal_length_and_shared_prefix():
    """Two arm motions share their first 40 readings (as in the method); centroids need the rest."""
    rng = np.random.default_rng(1)
    t = np.linspace(0, 1, 70)[:, None]

    def motion(k: int, n: int) -> np.ndarray:
        base = np.hstack([np.sin(3 * t), np.cos(2 * t)])
        tail = np.clip(t - 40 / 70, 0, None) * (3.0 if k else -3.0)
        return (base + tail + rng.normal(0, 0.03, base.shape))[:n]

    train = [motion(k, int(rng.integers(62, 71))) for k in (0, 1) for _ in range(10)]
    labels = [lab for k in (0, 1) for lab in [("up", "down")[k]] * 10]
    clf = HausdorffNN().fit(train, labels)
    assert clf.classes_ == ("down", "up")
    test = [motion(k, int(rng.integers(55, 71))) for k in (0, 1) for _ in range(5)]
    truth = [("up", "down")[k] for k in (0, 1) for _ in range(5)]
    assert list(clf.predict(test)) == truth
    # with only the shared prefix the two motions are indistinguishable: the distances nearly tie
    d = HausdorffNN(prefix=30).fit(train, labels).distances(test)
    assert np.abs(d[:, 0] - d[:, 1]).max() < 0.1


def test_segments_of_a_frame(frames, pepper):
    attrs = pepper.attribute_groups()["current"]
    seqs, labs = segments(frames[0], attrs, trim_steps=3)
    cmd = frames[0].df["commanded"].to_list()
    runs = 1 + sum(a != b for a, b in zip(cmd, cmd[1:]))
    assert len(seqs) == len(labs) and runs - 2 <= len(seqs) <= runs
    assert all(s.shape[1] == 20 and np.isfinite(s).all() for s in seqs)
    clf = HausdorffNN().fit(seqs, labs)
    test_seqs, test_labs = segments(frames[2], attrs, trim_steps=3)
    acc = np.mean(clf.predict(test_seqs) == np.asarray(test_labs, dtype=object))
    assert acc > 0.5  # chance 1/7


def test_errors():
    with pytest.raises(ModelError, match="not fitted"):
        HausdorffNN().predict([np.zeros((3, 2))])
    with pytest.raises(ModelError, match=r"expects non-empty sequences of shape \(n, d\), got \(0, 2\)"):
        HausdorffNN().fit([np.zeros((0, 2))], ["a"])
    clf = HausdorffNN().fit([np.zeros((3, 2))], ["a"])
    with pytest.raises(ModelError, match="fitted on 2 features, got 3"):
        clf.predict([np.zeros((3, 3))])
