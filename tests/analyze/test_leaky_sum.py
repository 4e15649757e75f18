"""analyze.physical._leaky_sum: the slip velocity's recursion over Python floats, bit for bit."""

from __future__ import annotations

import numpy as np

from proprio_logs.analyze.physical import _leaky_sum


def test_leaky_sum_is_the_recursion_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 3000
    decay = np.where(rng.random(n) < 0.3, 1.0, np.exp(-rng.random(n)))  # held (1.0) and leaking
    u = rng.normal(size=n) * 0.1
    want = np.zeros(n)
    for i in range(1, n):
        want[i] = want[i - 1] * decay[i] + u[i]
    got = _leaky_sum(decay, u)
    assert got.dtype == np.float64 and got.shape == (n,)
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    assert _leaky_sum(np.zeros(0), np.zeros(0)).shape == (0,)
