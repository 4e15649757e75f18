"""The online synchroniser emits exactly the rows the batch path computes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proprio_logs.errors import FusionError
from proprio_logs.fusion import StreamingFuser, fuse, fuse_streaming, nominal_periods
from proprio_logs.profiles import load_profile

from .synth import assert_equal_to_rounding, pepper_like, script_annotations

PROFILES = {name: load_profile(name) for name in ("pepper", "nao")}


def with_resample(p, mode: str):  # type: ignore[no-untyped-def]
    """``p`` with every sensor resampled by ``mode`` ("mixed": mean for the first sensor only)."""
    from dataclasses import replace

    if mode == "interp":
        return p
    return replace(p, sensors=tuple(replace(s, resample="mean" if mode == "mean" or k == 0 else "interp")
                                    for k, s in enumerate(p.sensors)))


def _assert_same(a, b) -> None:
    assert a.df.columns == b.df.columns
    np.testing.assert_array_equal(a.t_ns, b.t_ns)
    xa, xb = a.matrix(), b.matrix()
    np.testing.assert_array_equal(np.isnan(xa), np.isnan(xb))
    assert_equal_to_rounding(xb, xa)
    np.testing.assert_array_equal(a.valid, b.valid)
    assert a.df["commanded"].to_list() == b.df["commanded"].to_list()
    assert a.warnings == b.warnings


@settings(max_examples=50, deadline=None)
@given(
    profile=st.sampled_from(sorted(PROFILES)),
    seed=st.integers(0, 2**31 - 1),
    rates=st.tuples(st.floats(4, 120), st.floats(4, 60), st.floats(4, 60)),
    jitter=st.floats(0, 0.45),
    grid_hz=st.sampled_from([5.0, 10.0, 30.0]),
    gap=st.one_of(st.none(), st.tuples(st.integers(0, 2), st.floats(0.5, 5.0), st.floats(0.05, 2.5))),
    interleave=st.sampled_from(["time", "random", "sensor-bursts"]),
    mode=st.sampled_from(["interp", "mean", "mixed"]),
)
def test_streaming_equals_batch(profile, seed, rates, jitter, grid_hz, gap, interleave, mode) -> None:
    p = with_resample(PROFILES[profile], mode)
    names = [s.name for s in p.sensors]
    gaps = {names[gap[0]]: [(gap[1], gap[1] + gap[2])]} if gap else {}
    rec = pepper_like(p, 8.0, seed=seed, jitter=jitter, rates=dict(zip(names, rates)), gaps=gaps,
                      annotations=script_annotations(8.0, 1.5))
    batch = fuse(rec, p, rate_hz=grid_hz)
    rng = np.random.default_rng(seed)
    order = None
    if interleave == "random":  # any interleaving that keeps each sensor's own order
        order = rng.permutation(np.concatenate([[n] * len(rec.streams[n]) for n in names])).tolist()
    elif interleave == "sensor-bursts":  # whole chunks of one sensor, as a buffered driver delivers
        chunks = [(n, k) for n in names for k in range(0, len(rec.streams[n]), 17)]
        chunks.sort(key=lambda c: rec.streams[c[0]].t_ns[c[1]] + rng.integers(0, 5 * 10**8))
        order = [n for n, k in chunks for _ in range(min(17, len(rec.streams[n]) - k))]
    online = fuse_streaming(rec, p, rate_hz=grid_hz, order=order)
    _assert_same(batch, online)


def test_streaming_equals_batch_with_gaps_and_clipping() -> None:
    """To rounding: the IMU low-pass runs as a recursion online and block by block in batch
    (`fusion.filters.lfilter`); every other attribute bit for bit."""
    p = PROFILES["pepper"]
    rec = pepper_like(p, 30.0, seed=5, jitter=0.3, gaps={"joint": [(10.0, 12.0)], "imu": [(20.0, 21.0)]},
                      annotations=script_annotations(30.0))
    cur = rec.streams["current"]
    cur.values[100:110, 3] = 99.0  # out of range: clipped and reported alike
    batch, online = fuse(rec, p), fuse_streaming(rec, p)
    _assert_same(batch, online)
    xa, xb = batch.matrix(), online.matrix()
    filtered = [i for i, a in enumerate(batch.attributes) if "Low" in a or "High" in a]
    exact = np.setdiff1d(np.arange(xa.shape[1]), filtered)
    assert filtered and (xa[:, exact] == xb[:, exact])[np.isfinite(xa[:, exact])].all()
    assert 30 <= (~batch.valid).sum() <= 34  # 2 s + 1 s of jittered dropouts
    assert any("clipped" in w and "c_LShoulderRoll 10 of " in w for w in batch.warnings)


def test_rows_are_emitted_as_soon_as_every_sensor_passed_them() -> None:
    p = PROFILES["pepper"]
    rec = pepper_like(p, 5.0, seed=2)
    fuser = StreamingFuser(p, periods_ns=nominal_periods(rec, p))
    j, i, c = (rec.streams[n] for n in ("joint", "imu", "current"))
    assert fuser.push("imu", int(i.t_ns[0]), i.values[0]) == []
    assert fuser.push("current", int(c.t_ns[0]), c.values[0]) == []
    assert fuser.push("joint", int(j.t_ns[0]), j.values[0]) == []
    t0 = fuser.t0_ns
    assert t0 == fuse(rec, p).t_ns[0]
    # imu and current pass t0 ...
    for s, name in ((i, "imu"), (c, "current")):
        assert fuser.push(name, int(s.t_ns[1]), s.values[1]) == []
    # ... and the first joint reading after t0 completes row 0
    k = 1
    while j.t_ns[k] <= t0:
        assert fuser.push("joint", int(j.t_ns[k]), j.values[k]) == []
        k += 1
    rows = fuser.push("joint", int(j.t_ns[k]), j.values[k])
    assert [r.i for r in rows] == [0] and rows[0].t_ns == t0 and rows[0].valid
    assert_equal_to_rounding(rows[0].values, fuse(rec, p).matrix()[0])


def test_bounded_wait_for_a_silent_sensor_and_input_errors() -> None:
    p = PROFILES["pepper"]
    rec = pepper_like(p, 20.0, seed=3)
    periods = nominal_periods(rec, p)
    fuser = StreamingFuser(p, periods_ns=periods, max_skew_s=2.0)
    for name in ("joint", "imu", "current"):
        s = rec.streams[name]
        fuser.push(name, int(s.t_ns[0]), s.values[0])
    rows = []
    j, i = rec.streams["joint"], rec.streams["imu"]
    merged = sorted([(int(t), "joint", k) for k, t in enumerate(j.t_ns) if k]
                    + [(int(t), "imu", k) for k, t in enumerate(i.t_ns) if k])
    for t, name, k in merged:  # the current sensor goes silent
        rows += fuser.push(name, t, rec.streams[name].values[k])
    assert rows and not any(r.valid for r in rows)
    assert all(np.isnan(r.values[-20:]).all() and np.isfinite(r.values[:-20]).all() for r in rows)
    assert len(rows) >= 20 * 10 - 2 * 10 - 5  # at most ~max_skew_s of rows held back
    assert fuser.warnings[-1].endswith("emitted invalid because a sensor lagged more than 2 s behind the others.")
    # an old reading is dropped, not fused
    s = rec.streams["joint"]
    assert fuser.push("joint", int(s.t_ns[5]), s.values[5]) == []
    assert "Sensor 'joint': 1 reading(s) not later than the previous one were dropped." in fuser.warnings
    with pytest.raises(FusionError, match=r"unknown sensor 'lidar'; profile 'pepper' has \['joint', 'imu', 'current'\]"):
        fuser.push("lidar", 0, np.zeros(1))
    with pytest.raises(FusionError, match=r"periods_ns lacks 'current'"):
        StreamingFuser(p, periods_ns={"joint": 2e7, "imu": 1e8})
    silent = StreamingFuser(p, periods_ns=periods, max_skew_s=1.0)
    with pytest.raises(FusionError, match=r"sensor\(s\) \['imu', 'current'\] sent no reading within 1 s"):
        for k in range(100):
            silent.push("joint", int(s.t_ns[k]), s.values[k])


def test_explicit_t0_starts_the_grid_there() -> None:
    p = PROFILES["pepper"]
    rec = pepper_like(p, 6.0, seed=4)
    batch = fuse(rec, p)
    t0 = int(batch.t_ns[0]) - 3 * 10**8  # before a sensor's first reading: rows start where all have data
    fuser = StreamingFuser(p, periods_ns=nominal_periods(rec, p), t0_ns=t0)
    rows = []
    for name, s in rec.streams.items():
        for k in range(len(s)):
            rows += fuser.push(name, int(s.t_ns[k]), s.values[k])
    t = np.array([r.t_ns for r in rows])
    np.testing.assert_array_equal(t, batch.t_ns)
    assert_equal_to_rounding(np.stack([r.values for r in rows]), batch.matrix())


@pytest.mark.parametrize("mode", ["mean", "mixed"])
def test_bin_means_stream_bit_for_bit(mode: str) -> None:
    """``resample = "mean"``: the streaming path sums each bin in the batch path's order (every
    bit of every attribute but the IMU low/high-pass ones, which `_assert_same` checks to rounding)."""
    p = with_resample(PROFILES["pepper"], mode)
    rec = pepper_like(p, 30.0, seed=7, jitter=0.3, rates={"joint": 200.0, "current": 50.0, "imu": 100.0},
                      gaps={"imu": [(20.0, 21.0)]}, annotations=script_annotations(30.0))
    batch, online = fuse(rec, p), fuse_streaming(rec, p)
    _assert_same(batch, online)
    xa, xb = batch.matrix(), online.matrix()
    exact = [i for i, name in enumerate(batch.attributes) if "Low" not in name and "High" not in name]
    assert 0 < len(exact) < xa.shape[1]
    assert np.array_equal(xa[:, exact].view(np.int64), xb[:, exact].view(np.int64))  # every bit, NaNs included
    assert not np.array_equal(xa, fuse(rec, PROFILES["pepper"]).matrix(), equal_nan=True)
