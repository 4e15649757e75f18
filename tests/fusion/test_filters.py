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
    and without an initial state: the block form equals the recursion to rounding, and what
    goes to scipy (order > 2, a pole beyond MAX_POLE) is scipy's result exactly."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, d)) * 10 + 3
    b, a = filters.butter(order, cutoff, 1.0)
    zi = filters.lfilter_zi(b, a)[:, None] * (x[0] if n else np.ones(d))[None, :] if steady else None
    got = filters.lfilter(b, a, x, zi)
    ref = signal.lfilter(b, a, x, axis=0, zi=zi)[0] if zi is not None else signal.lfilter(b, a, x, axis=0)
    assert got.shape == (n, d)
    if order > 2 or np.abs(np.roots(a)).max() > filters.MAX_POLE:
        assert np.array_equal(got, ref)
    else:
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-11)


def test_block_form_stays_near_a_long_double_recursion_where_it_is_used():
    """At the lowest cutoff the block form takes (pole radius MAX_POLE), over 36,000 readings of a
    random walk: within 1e-11 of the signal's scale of the exact recursion."""
    cutoff = 0.0041  # of the rate: the order-2 Butterworth's pole radius is just under MAX_POLE
    b, a = filters.butter(2, cutoff, 1.0)
    assert 0.98 < np.abs(np.roots(a)).max() <= filters.MAX_POLE
    x = np.cumsum(np.random.default_rng(3).normal(size=36_000))
    bl, al = b.astype(np.longdouble), a.astype(np.longdouble)
    z0 = z1 = np.longdouble(0)
    exact = np.empty(len(x), dtype=np.longdouble)
    for i, v in enumerate(x.astype(np.longdouble)):
        y = z0 + bl[0] * v
        z0, z1 = z1 + bl[1] * v - al[1] * y, bl[2] * v - al[2] * y
        exact[i] = y
    err = np.abs(filters.lfilter(b, a, x) - exact.astype(np.float64)).max()
    assert err < 1e-11 * np.abs(x).max()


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
@pytest.mark.parametrize("block", [filters.MEDIAN_BLOCK, 1000])
def test_running_median_is_median_filter_nearest(size, block, monkeypatch):
    """Bit for bit, across the blocks it works in (block 1000: 4 windows of 211 per block)."""
    monkeypatch.setattr(filters, "MEDIAN_BLOCK", block)
    x = np.random.default_rng(size).normal(size=500)
    x[100:140] = 7.0
    assert np.array_equal(filters.running_median(x, size), ndimage.median_filter(x, size=size, mode="nearest"))


def test_running_median_is_nan_where_a_window_holds_a_nan():
    x = np.arange(50, dtype=float)
    x[20] = np.nan
    got = filters.running_median(x, 5)
    assert np.isnan(got[18:23]).all() and not np.isnan(np.delete(got, range(18, 23))).any()
    assert got[10] == 10.0
    with pytest.raises(ValueError, match="odd"):
        filters.running_median(x, 4)
