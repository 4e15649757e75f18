"""The residuals' per-recording baselines (`analyze.physical.residuals`)."""

from __future__ import annotations

import warnings

import numpy as np

from proprio_logs.analyze.physical.residuals import slow_baseline


def test_a_gap_in_the_slow_baseline_is_filled_without_a_warning() -> None:
    """Seconds of NaN (a sensor gap) are a block of its own: filled from the others, quietly."""
    x = np.full(100, 2.0)
    x[30:50] = np.nan
    x[60:] = 4.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        base = slow_baseline(x, rate_hz=10.0, window_s=1.0)
    assert base.shape == (100,) and np.isfinite(base).all()
    assert (base[:25] == 2.0).all() and (base[-5:] == 4.0).all()
