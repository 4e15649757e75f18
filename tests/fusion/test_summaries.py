"""Per-step summaries of fast streams: what they measure, and the same bits one window at a time."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.fusion.summaries import POWER_FLOOR, summaries_on_grid, summarise, summary_names

EDGES = (1.0, 5.0, 12.0, 30.0, 50.0)


def _stream(rate: float, seconds: float, signal, jitter_ns: int = 0, seed: int = 0):
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0, seconds, 1 / rate) * 1e9).astype(np.int64)
    if jitter_ns:
        t = t + rng.integers(-jitter_ns, jitter_ns, len(t))
        t.sort()
    return t, signal(t / 1e9, rng)


def test_names_attribute_by_attribute() -> None:
    assert summary_names(["ax", "ay"], ["rms", "std"], [1, 5, 10]) == (
        "ax_rms",
        "ax_std",
        "ax_band0",
        "ax_band1",
        "ay_rms",
        "ay_std",
        "ay_band0",
        "ay_band1",
    )


def test_a_tone_lands_in_its_band_and_stats_are_right() -> None:
    t, x = _stream(100.0, 10.0, lambda s, rng: np.c_[np.sin(2 * np.pi * 20 * s), 0.5 + 0 * s])
    grid = np.arange(2_000_000_000, 9_000_000_000, 100_000_000, dtype=np.int64)
    out = summaries_on_grid(t, x, grid, 500_000_000, 1e7, ("rms", "std", "range"), EDGES)
    assert out.shape == (len(grid), 2 * (3 + 4))
    tone, const = out[:, :7], out[:, 7:]
    np.testing.assert_allclose(tone[:, 0], np.sqrt(0.5), rtol=0.03)  # rms of a unit sine
    np.testing.assert_allclose(tone[:, 1], np.sqrt(0.5), rtol=0.03)
    assert np.all(tone[:, 2] > 1.9)
    bands = tone[:, 3:]
    assert np.all(np.argmax(bands, axis=1) == 2)  # 12-30 Hz holds 20 Hz
    assert np.all(bands[:, 2] - bands[:, [0, 1, 3]].max(axis=1) > 2)  # by 2 decades at least
    np.testing.assert_array_equal(const[:, 0], 0.5)
    np.testing.assert_array_equal(const[:, 1:3], 0.0)
    np.testing.assert_allclose(const[:, 3:], np.log10(POWER_FLOOR), atol=1e-6)


def test_white_noise_power_is_its_variance_whatever_the_window() -> None:
    t, x = _stream(200.0, 60.0, lambda s, rng: rng.normal(0, 0.1, (len(s), 1)))
    grid = np.arange(3_000_000_000, 59_000_000_000, 250_000_000, dtype=np.int64)
    for window in (200_000_000, 1_000_000_000):
        band = summaries_on_grid(t, x, grid, window, 5e6, (), (2.0, 90.0))[:, 0]
        assert abs(np.median(band) - np.log10(0.01)) < 0.15


def test_one_window_alone_gives_the_same_bits_as_among_many() -> None:
    t, x = _stream(97.0, 20.0, lambda s, rng: rng.normal(0, 1, (len(s), 3)), jitter_ns=2_000_000, seed=3)
    grid = np.arange(1_000_000_000, 19_000_000_000, 100_000_000, dtype=np.int64)
    stats, window = ("rms", "std", "range"), 400_000_000
    batch = summaries_on_grid(t, x, grid, window, 1e9 / 97, stats, EDGES)
    for i in range(0, len(grid), 7):
        sel = (t > grid[i] - window) & (t <= grid[i])
        one = summarise(t[sel][None, :], x[sel][None, :, :], stats, EDGES)[0]
        np.testing.assert_array_equal(one, batch[i])


def test_a_gap_in_the_window_is_nan() -> None:
    t, x = _stream(100.0, 10.0, lambda s, rng: rng.normal(0, 1, (len(s), 1)))
    keep = (t < 4_000_000_000) | (t > 4_400_000_000)
    grid = np.array([3_500_000_000, 4_500_000_000, 4_700_000_000, 6_000_000_000], dtype=np.int64)
    out = summaries_on_grid(t[keep], x[keep], grid, 500_000_000, 1e7, ("std",), EDGES)
    assert np.isfinite(out[0]).all() and np.isnan(out[1]).all() and np.isfinite(out[2:]).all()


def test_unknown_statistic_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown summary statistic"):
        summarise(np.zeros((1, 5), np.int64), np.zeros((1, 5, 1)), ("kurtosis",), ())
