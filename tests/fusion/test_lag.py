"""fusion.lag.motion_energy: the NaN-free fast path and the masked path give the same energy."""

from __future__ import annotations

import numpy as np

from proprio_logs.fusion.lag import motion_energy


def test_fast_path_equals_the_masked_path_and_nan_rows_are_skipped():
    rng = np.random.default_rng(4)
    n, d = 2000, 6
    t = np.arange(n, dtype=np.int64) * 100_000_000
    x = np.cumsum(rng.normal(size=(n, d)) * np.array([1, 2, 5, 0.1, 10, 3]), axis=0)
    x[:, 2] = 7.0  # a constant attribute: no spread, left out
    mid, fast = motion_energy(t, x)
    masked = np.column_stack([x, np.full(n, np.nan)])  # an all-NaN attribute forces the masked path
    _, slow = motion_energy(t, masked)
    assert np.array_equal(mid, t[:-1] + 50_000_000)
    np.testing.assert_allclose(fast, slow, rtol=1e-13, atol=0)
    dx = np.diff(x[:, [0, 1, 3, 4, 5]], axis=0)
    np.testing.assert_allclose(fast, ((dx / dx.std(axis=0)) ** 2).mean(axis=1), rtol=1e-13)
    holes = x.copy()
    holes[100] = np.nan  # a row with no data: its two intervals have no energy
    _, e = motion_energy(t, holes)
    assert np.isnan(e[99]) and np.isnan(e[100]) and np.isfinite(np.delete(e, [99, 100])).all()
