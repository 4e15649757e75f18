"""fusion.filters against scipy.signal / scipy.ndimage, the functions they replace on the hot path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage, signal

from proprio_logs.fusion import filters


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("btype", ["low", "high"])
@pytest.mark.parametrize(("cutoff", "fs"), [(0.3, 10.0), (2.0, 50.0), (0.05, 10.0), (45.0, 100.0)])
def test_butter_matches_scipy(order, btype, cutoff, fs):
    b, a = filters.butter(order, cutoff, fs, btype)
    rb, ra = signal.butter(order, cutoff, btype=btype, fs=fs)
    np.testing.assert_allclose(b, rb, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(a, ra, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(filters.lfilter_zi(b, a), signal.lfilter_zi(rb, ra), rtol=1e-11, atol=1e-13)


def test_butter_refuses_a_cutoff_at_or_past_nyquist():
    with pytest.raises(ValueError, match="cutoff"):
        filters.butter(2, 5.0, 10.0)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(0, 700),
    d=st.integers(1, 4),
    order=st.integers(1, 4),
    cutoff=st.floats(0.02, 0.45),
    seed=st.integers(0, 2**31),
    steady=st.booleans(),
)
def test_lfilter_matches_scipy_at_every_length(n, d, order, cutoff, seed, steady):
    """Any length (blocks, a partial last block, shorter than a block, empty), any order, with
    and without an initial state: the block form equals the recursion to rounding."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, d)) * 10 + 3
    b, a = filters.butter(order, cutoff, 1.0)
    zi = filters.lfilter_zi(b, a)[:, None] * (x[0] if n else np.ones(d))[None, :] if steady else None
    got = filters.lfilter(b, a, x, zi)
    ref = signal.lfilter(b, a, x, axis=0, zi=zi)[0] if zi is not None else signal.lfilter(b, a, x, axis=0)
    assert got.shape == (n, d)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-11)


def test_lfilter_of_a_vector_and_of_a_long_slow_filter():
    """A 0.05 Hz high-pass at 10 Hz (poles near 1, slow to forget) over 36,000 readings."""
    x = np.cumsum(np.random.default_rng(1).normal(size=36_000))
    b, a = filters.butter(2, 0.05, 10.0, "high")
    zi = filters.lfilter_zi(b, a) * x[0]
    got = filters.lfilter(b, a, x, zi)
    ref = signal.lfilter(b, a, x, zi=zi)[0]
    assert got.shape == x.shape
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(x).max())


@pytest.mark.parametrize("n", [10, 11, 64, 65, 1000])
@pytest.mark.parametrize("btype", ["low", "high"])
def test_filtfilt_matches_sosfiltfilt(n, btype):
    x = np.random.default_rng(n).normal(size=(n, 3)).cumsum(axis=0)
    b, a = filters.butter(2, 0.05 if btype == "high" else 1.0, 10.0, btype)
    ref = signal.sosfiltfilt(signal.butter(2, 0.05 if btype == "high" else 1.0, btype=btype, fs=10.0, output="sos"), x, axis=0)
    np.testing.assert_allclose(filters.filtfilt(b, a, x), ref, rtol=1e-10, atol=1e-10)


def test_filtfilt_needs_more_readings_than_its_padding():
    b, a = filters.butter(2, 1.0, 10.0)
    with pytest.raises(ValueError, match="more than 9"):
        filters.filtfilt(b, a, np.zeros(9))


@pytest.mark.parametrize("size", [1, 3, 211])
def test_running_median_is_median_filter_nearest(size):
    x = np.random.default_rng(size).normal(size=500)
    x[100:140] = 7.0
    assert np.array_equal(filters.running_median(x, size), ndimage.median_filter(x, size=size, mode="nearest"))
    with pytest.raises(ValueError, match="odd"):
        filters.running_median(x, 4)
