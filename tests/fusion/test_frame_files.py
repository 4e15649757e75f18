"""Fusion of real files: written by the project's writer, shipped samples, a real rosbag2."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.fusion import fuse, fuse_streaming
from proprio_logs.ingest import open_recording
from proprio_logs.profiles import load_profile, match_profile, parse_profile

from .synth import assert_equal_to_rounding, pepper_like, script_annotations, write_mcap

SAMPLES = sorted(p for p in (__import__("pathlib").Path(__file__).resolve().parents[2] / "sample_logs").glob("*")
                 if p.suffix in (".mcap", ".bag") or (p / "metadata.yaml").is_file())


def _assert_same(a, b) -> None:
    np.testing.assert_array_equal(a.t_ns, b.t_ns)
    xa, xb = a.matrix(), b.matrix()
    np.testing.assert_array_equal(np.isnan(xa), np.isnan(xb))
    assert_equal_to_rounding(xb, xa)
    assert a.df["commanded"].to_list() == b.df["commanded"].to_list() and a.warnings == b.warnings


def test_mcap_round_trip_fuses_like_the_recording_it_was_written_from(tmp_path) -> None:
    p = load_profile("pepper")
    rec = pepper_like(p, 15.0, seed=11, jitter=0.2, gaps={"current": [(6.0, 8.0)]},
                      annotations=script_annotations(15.0))
    path = write_mcap(rec, p, tmp_path / "synthetic.mcap")
    from_file = open_recording(path, p)
    a, b = fuse(rec, p), fuse(from_file, p)
    _assert_same(a, b)
    _assert_same(b, fuse_streaming(from_file, p))
    assert b.source == str(path) and (~b.valid).sum() >= 19


@pytest.mark.parametrize("sample", SAMPLES, ids=[p.name for p in SAMPLES])
def test_streaming_equals_batch_on_shipped_samples(sample) -> None:
    rec = open_recording(sample)
    p = load_profile(match_profile({t: i.type for t, i in rec.meta.topics.items()}) or "pepper")
    _assert_same(fuse(rec, p), fuse_streaming(rec, p))


def test_shipped_samples_exist_once_the_simulator_ships_them() -> None:
    if not SAMPLES:
        pytest.skip("sample_logs/ holds no recordings yet")
    assert SAMPLES


def test_real_rosbag2_imu_only_at_10_hz(shared) -> None:
    bag = shared / "realbags" / "plotjuggler" / "rosbag2_test"
    p = parse_profile({
        "name": "imu-only", "rate_hz": 10, "classes": ["still", "moving"],
        "sensors": [{"name": "imu", "kind": "imu", "topic": "/imu", "outputs": [
            {"field": "angular_velocity", "name": "Gyro"},
            {"field": "linear_acceleration", "name": "AccLow", "transform": "low", "cutoff_hz": 0.3},
            {"field": "linear_acceleration", "name": "AccHigh", "transform": "high", "cutoff_hz": 0.3},
            {"field": "orientation", "name": "Q"},
        ]}],
    })
    rec = open_recording(bag, p)
    t_in = rec.streams["imu"].t_ns
    f = fuse(rec, p)
    t = f.t_ns
    assert np.all(np.diff(t) == 100_000_000)  # one row per 0.1 s
    assert t[0] >= t_in[0] and t[0] - t_in[0] < 100_000_000 and t[0] % 100_000_000 == 0
    assert t[-1] < t_in[-1] <= t[-1] + 100_000_000  # over the whole span, nothing extrapolated
    assert len(f) == 626 and f.valid.all() and f.warnings == ()
    assert f.attributes == ("GyroX", "GyroY", "GyroZ", "AccLowX", "AccLowY", "AccLowZ",
                            "AccHighX", "AccHighY", "AccHighZ", "QW", "QX", "QY", "QZ")
    _assert_same(f, fuse_streaming(rec, p))
