"""Per-step summaries of fast streams: what they measure, and the same bits one window at a time."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from proprio_logs.errors import ProfileError
from proprio_logs.fusion.frame import fuse
from proprio_logs.fusion.streaming import fuse_streaming
from proprio_logs.fusion.summaries import POWER_FLOOR, summaries_on_grid, summarise, summary_names
from proprio_logs.profiles import load_profile
from proprio_logs.profiles.loader import parse_profile
from proprio_logs.profiles.render import render_profile

from .synth import assert_equal_to_rounding, pepper_like, script_annotations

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


# --- wired into profiles and both fusion paths ---------------------------------------------

SUMMARY = {"window_s": 0.5, "stats": ["rms", "std", "range"], "bands_hz": [5.0, 10.0, 25.0, 50.0]}


def _pepper_with_summaries(on: tuple[int, ...] = (0, 1)) -> object:
    d = tomllib.loads(load_profile("pepper").text)
    for i in on:
        d["sensors"][i]["summary"] = dict(SUMMARY)
    return parse_profile(d)


def test_profile_summary_keys_attributes_rendering_and_hash() -> None:
    pepper = load_profile("pepper")
    assert all("summary" not in s for s in pepper.to_dict()["sensors"])  # shipped hashes unchanged
    prof = _pepper_with_summaries((1,))
    imu = prof.sensors[1]
    base = imu.value_attributes
    assert imu.attributes[: len(base)] == base
    assert imu.attributes[len(base) : len(base) + 6] == tuple(
        f"{base[0]}_{s}" for s in ("rms", "std", "range", "band0", "band1", "band2")
    )
    assert len(prof.attributes) == len(pepper.attributes) + 6 * len(base)
    again = parse_profile(tomllib.loads(render_profile(prof)))
    assert again.hash == prof.hash != pepper.hash


@pytest.mark.parametrize(
    ("summary", "says"),
    [
        ({"window_s": 0}, "window_s' must be a window in seconds"),
        ({"window_s": float("nan")}, "window_s' must be a window in seconds"),
        ({"window_s": 0.5, "stats": ["kurtosis"]}, "stats' must be a list of distinct names"),
        ({"window_s": 0.5, "bands_hz": [10, 5]}, "bands_hz' must be no edges, or 2 to 32 increasing"),
        ({"window_s": 0.5, "bands_hz": [5]}, "bands_hz' must be no edges"),
        ({"window_s": 0.5, "stats": []}, "stats' must be a statistic or band edges"),
        ({"window_s": 0.5, "bandz": [1, 2]}, "unknown key 'sensors[0].summary.bandz'"),
    ],
)
def test_profile_summary_errors(summary: dict, says: str) -> None:
    d = tomllib.loads(load_profile("pepper").text)
    d["sensors"][0]["summary"] = summary
    with pytest.raises(ProfileError, match=None) as e:
        parse_profile(d)
    assert says in str(e.value)


def test_fused_summaries_streaming_equal_batch() -> None:
    prof = _pepper_with_summaries()
    rec = pepper_like(
        prof,
        20.0,
        seed=4,
        jitter=0.2,
        rates={"joint": 100.0, "imu": 100.0},
        gaps={"joint": [(9.0, 9.6)]},
        annotations=script_annotations(20.0),
    )
    batch = fuse(rec, prof)
    stream = fuse_streaming(rec, prof)
    assert batch.attributes == prof.attributes
    n = min(len(batch.df), len(stream.df))
    joint = [a for a in prof.sensors[0].attributes]
    np.testing.assert_array_equal(batch.df[joint][:n].to_numpy(), stream.df[joint][:n].to_numpy())  # bit for bit
    imu = list(prof.sensors[1].attributes)
    assert_equal_to_rounding(
        stream.df[imu][:n].to_numpy(), batch.df[imu][:n].to_numpy(), rel=1e-9
    )  # at 100 Hz the 0.3 Hz low-pass itself rounds to 1e-11 of 12
    rms = batch.df[f"{joint[0]}_rms"].to_numpy()
    assert np.isfinite(rms[batch.df["valid"].to_numpy()]).all()
    t = (batch.df["t_ns"].to_numpy() - rec.meta.start_ns) / 1e9
    assert np.isnan(rms[(t > 9.1) & (t < 9.5)]).all()  # the gap
