"""A training recording that yields no window (an arm's ~24-step cycle under a longer window) is
left out of the feature statistics with a note, never a crash (issue 22: UR3 CobotOps)."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.errors import ModelError
from proprio_logs.learn.ood import FeatureStats, windowless
from proprio_logs.learn.synthetic import synthetic_frame
from proprio_logs.learn.train import train


def test_sequences_without_a_window_are_left_out_of_the_fit() -> None:
    rng = np.random.default_rng(0)
    f, y = rng.normal(0, 1, (400, 6)), rng.integers(0, 2, 400)
    short = (np.zeros((12, 0), np.float32), np.full(12, -1))  # fewer steps than the window: no feature column
    gaps = (np.full((50, 6), np.nan), np.zeros(50, np.int64))  # steps, none of them a whole window
    seqs = [(f[:200], y[:200]), short, gaps, (f[200:], y[200:])]
    assert windowless(seqs) == [1, 2]
    fitted = FeatureStats.fit(seqs, n_classes=2)
    alone = FeatureStats.fit([seqs[0], seqs[3]], n_classes=2)
    np.testing.assert_array_equal(fitted.precision, alone.precision)
    assert fitted.threshold == alone.threshold
    d = fitted.distance(f[:7])  # fewer steps than the smoothing: each the mean of those within 5 steps
    np.testing.assert_allclose(fitted.step_scores(f[:7]), [d[max(0, i - 5) : i + 6].mean() for i in range(7)])
    FeatureStats.fit([seqs[0], (f[200:207], y[200:207])], n_classes=2)
    with pytest.raises(ModelError, match="two labelled training windows"):
        FeatureStats.fit([short, gaps], n_classes=2)


def test_training_with_a_recording_shorter_than_the_window_notes_it(pepper) -> None:
    frames = [synthetic_frame(pepper, seed=s, n_steps=600, source=f"long{s}.mcap") for s in (1, 2)]
    frames.append(synthetic_frame(pepper, seed=3, n_steps=20, source="short.mcap"))  # 20 steps < 31
    res = train(frames, pepper, kind="tcn", epochs=1, seed=0)
    assert res.stats.penultimate is not None
    assert any("short.mcap" in n and "no whole window of 31 steps" in n for n in res.notes)
    assert not any("long1.mcap" in n for n in res.notes)
