"""Batch resampling against independent computations on known signals."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.errors import FusionError
from proprio_logs.fusion import fuse
from proprio_logs.fusion.grid import anchor_t0, grid_times
from proprio_logs.profiles import parse_profile
from proprio_logs.types import Annotations, Recording, RecordingMeta, Stream

from .synth import START_NS, times


def _profile(**extra: object):
    return parse_profile({
        "name": "two", "rate_hz": 10, "classes": ["a", "b"], **extra,
        "sensors": [
            {"name": "fast", "kind": "fields", "topic": "/f", "paths": ["x", "y"], "names": ["FastX", "FastY"]},
            {"name": "slow", "kind": "fields", "topic": "/s", "paths": ["z"], "names": ["SlowZ"]},
        ],
    })


def _rec(fast_t: np.ndarray, fast_v: np.ndarray, slow_t: np.ndarray, slow_v: np.ndarray) -> Recording:
    return Recording(
        streams={
            "fast": Stream("fast", "/f", "t", fast_t, fast_v, ("x", "y")),
            "slow": Stream("slow", "/s", "t", slow_t, slow_v[:, None], ("z",)),
        },
        annotations=Annotations.empty(),
        meta=RecordingMeta(path=__import__("pathlib").Path("mem.mcap"), format="test"),
    )


def test_grid_anchor_and_extent() -> None:
    assert anchor_t0([1_000_000_001, 999], 10) == 1_100_000_000
    assert anchor_t0([1_100_000_000], 10) == 1_100_000_000
    g = grid_times(1_100_000_000, 1_400_000_000, 10)
    assert g.tolist() == [1_100_000_000, 1_200_000_000, 1_300_000_000]  # strictly before the end
    g3 = grid_times(0, 10**9, 3)
    assert g3.tolist() == [0, 333_333_333, 666_666_667]


def test_linear_ramp_is_reproduced_exactly_at_irregular_times() -> None:
    rng = np.random.default_rng(3)
    ft = times(47.0, 30, jitter=0.45, rng=rng)
    st = times(9.0, 30, jitter=0.45, rng=rng, start_ns=START_NS + 7_000_000)
    ramp = lambda t: (t - START_NS) / 1e9 * 0.25 - 3.0  # noqa: E731
    f = fuse(_rec(ft, np.stack([ramp(ft), -2 * ramp(ft)], 1), st, ramp(st)), _profile())
    t = f.t_ns
    assert t[0] == anchor_t0([ft[0], st[0]], 10) and t[0] >= max(ft[0], st[0])
    assert t[-1] < min(ft[-1], st[-1]) and np.all(np.diff(t) == 100_000_000)
    assert t[-1] + 100_000_000 >= min(ft[-1], st[-1])  # stops exactly where a sensor ends
    x = f.matrix()
    np.testing.assert_allclose(x[:, 0], ramp(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(x[:, 1], -2 * ramp(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(x[:, 2], ramp(t), rtol=0, atol=1e-12)
    assert f.valid.all() and f.warnings == ()
    assert f.df.columns == ["t_ns", "FastX", "FastY", "SlowZ", "valid", "commanded", "near_transition"]


def test_sine_at_irregular_times_within_the_interpolation_error_bound() -> None:
    rng = np.random.default_rng(4)
    amp, omega = 1.7, 2 * np.pi * 0.9
    ft = times(40.0, 20, jitter=0.4, rng=rng)
    st = times(11.0, 20, jitter=0.4, rng=rng)
    sine = lambda t: amp * np.sin(omega * (t - START_NS) / 1e9)  # noqa: E731
    f = fuse(_rec(ft, np.stack([sine(ft), sine(ft)], 1), st, sine(st)), _profile())
    for col, tt in ((0, ft), (2, st)):
        j = np.searchsorted(tt, f.t_ns, side="right") - 1
        h = (tt[j + 1] - tt[j]) / 1e9
        bound = h**2 / 8 * amp * omega**2  # |f - L| <= h^2/8 max|f''|
        err = np.abs(f.matrix()[:, col] - sine(f.t_ns))
        assert (err <= bound + 1e-12).all()
        assert err.max() > 0.05 * bound.max()  # and it really is interpolating, not sampling


def test_two_second_dropout_invalidates_exactly_its_span() -> None:
    ft = times(50.0, 20)
    st = times(10.0, 20, gaps=[(8.0, 10.0)])
    f = fuse(_rec(ft, np.ones((len(ft), 2)), st, np.ones(len(st))), _profile())
    t_prev = st[st <= START_NS + 8 * 10**9][-1]
    t_new = st[st >= START_NS + 10 * 10**9][0]
    expect_invalid = (f.t_ns >= t_prev) & (f.t_ns < t_new)
    assert expect_invalid.sum() == 20
    np.testing.assert_array_equal(~f.valid, expect_invalid)
    x = f.matrix()
    assert np.isnan(x[expect_invalid, 2]).all() and np.isfinite(x[:, :2]).all()
    np.testing.assert_array_equal(x[~expect_invalid, 2], 1.0)
    assert f.warnings == (
        f"Sensor 'slow': no reading for 2.000 s from {(t_prev - f.t_ns[0]) / 1e9:.3f} s to "
        f"{(t_new - f.t_ns[0]) / 1e9:.3f} s (limit 0.300 s): 20 grid row(s) invalid.",
        f"20 of {len(f)} grid rows are invalid (rows missing a value, by sensor: slow 20).",
    )
    # a wider limit bridges the gap (interpolating a constant gives the constant)
    g = fuse(_rec(ft, np.ones((len(ft), 2)), st, np.ones(len(st))), _profile(), max_gap_factor=30)
    assert g.valid.all()
    # a nominal period given explicitly replaces the median
    h = fuse(_rec(ft, np.ones((len(ft), 2)), st, np.ones(len(st))), _profile(), periods_ns={"slow": 1e9})
    assert h.valid.all()


def test_errors_name_the_problem() -> None:
    ft = times(50.0, 5)
    st = times(10.0, 5, start_ns=START_NS + 60 * 10**9)
    with pytest.raises(FusionError, match=r"do not overlap on any 10 Hz grid point \(spans: fast"):
        fuse(_rec(ft, np.ones((len(ft), 2)), st, np.ones(len(st))), _profile())
    rec = _rec(ft, np.ones((len(ft), 2)), ft[:1], np.ones(1))
    with pytest.raises(FusionError, match=r"Sensor 'slow' \(topic /s\) of mem.mcap has 1 reading\(s\); fusion needs at least 2"):
        fuse(rec, _profile())
    rec2 = Recording({"fast": rec.streams["fast"]}, rec.annotations, rec.meta)
    with pytest.raises(FusionError, match=r"has no stream for sensor 'slow' of profile 'two' \(it has \['fast'\]\)"):
        fuse(rec2, _profile())


def test_many_gaps_are_summarised_and_missing_values_invalidate_rows() -> None:
    ft = times(50.0, 60)
    st = times(10.0, 60, gaps=[(k + 0.1, k + 0.9) for k in range(2, 50, 4)])  # 12 dropouts
    sv = np.ones(len(st))
    sv[-20] = np.nan  # a message without the value
    f = fuse(_rec(ft, np.ones((len(ft), 2)), st, sv), _profile())
    gaps = [w for w in f.warnings if "no reading for" in w]
    assert len(gaps) == 10
    assert "Sensor 'slow': 2 more gap(s) (16 grid row(s) invalid)." in f.warnings
    assert f.warnings[-1] == f"{12 * 8 + 2} of {len(f)} grid rows are invalid (rows missing a value, by sensor: slow {12 * 8 + 2})."
