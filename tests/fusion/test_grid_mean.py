"""``resample = "mean"``: a fast stream averaged over each grid step (issue 13, point 13)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.errors import ProfileError
from proprio_logs.fusion.grid import bin_means, resample
from proprio_logs.ingest.profile_draft import draft_profile
from proprio_logs.profiles import load_profile
from proprio_logs.profiles.loader import parse_profile
from proprio_logs.profiles.render import render_profile
from proprio_logs.writers import RecordingWriter


def test_bin_mean_by_hand() -> None:
    t = np.array([0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100], dtype=np.int64)
    v = np.arange(11, dtype=np.float64).reshape(-1, 1) ** 2
    grid = np.array([30, 60, 90], dtype=np.int64)
    means, count = bin_means(t, v, grid, 30)
    assert count.tolist() == [3, 3, 3]  # (t_i - 30, t_i]
    assert means[:, 0].tolist() == [(1 + 4 + 9) / 3, (16 + 25 + 36) / 3, (49 + 64 + 81) / 3]
    out, gaps = resample("s", t, v, grid, 100.0, mode="mean", width_ns=30)
    assert out[:, 0].tolist() == means[:, 0].tolist() and gaps == []
    interp, _ = resample("s", t, v, grid, 100.0)
    assert interp[:, 0].tolist() == [9.0, 36.0, 81.0]
    # a step without a reading falls back to interpolation; a gap is NaN in both modes
    t2 = np.array([0, 10, 50, 200, 210], dtype=np.int64)
    v2 = np.array([[0.0], [1.0], [5.0], [20.0], [21.0]])
    out, gaps = resample("s", t2, v2, np.array([10, 40, 100], dtype=np.int64), 60.0, mode="mean", width_ns=30)
    assert out[0, 0] == 0.5 and out[1, 0] == 1.0 + 4.0 * 30 / 40 and np.isnan(out[2, 0]) and len(gaps) == 1


def test_profile_key_checked_rendered_and_hash_kept() -> None:
    pepper = load_profile("pepper")
    assert all(s.resample == "interp" for s in pepper.sensors)
    assert all("resample" not in s for s in pepper.to_dict()["sensors"])  # shipped hashes unchanged
    d = tomllib.loads(pepper.text)
    d["sensors"][1]["resample"] = "mean"
    mean = parse_profile(d)
    assert mean.sensors[1].resample == "mean" and mean.hash != pepper.hash
    again = parse_profile(tomllib.loads(render_profile(mean)))
    assert again.hash == mean.hash and again.sensors[1].resample == "mean"
    d["sensors"][1]["resample"] = "average"
    with pytest.raises(ProfileError) as e:
        parse_profile(d)
    assert str(e.value) == "Profile <dict>: 'sensors[1].resample' must be 'interp' or 'mean', got 'average'."


def test_profile_init_proposes_mean_for_streams_much_faster_than_the_grid(tmp_path: Path) -> None:
    path = tmp_path / "fast.mcap"
    t0 = 1_700_000_000_000_000_000
    rng = np.random.default_rng(0)
    with RecordingWriter(path) as w:  # type: ignore[arg-type]
        for i in range(2000):  # IMU at 200 Hz, joints at 20 Hz, for 10 s
            t = t0 + i * 5_000_000
            w.write("/imu", "sensor_msgs/msg/Imu", t, {
                "angular_velocity": dict(zip("xyz", rng.normal(size=3))),
                "linear_acceleration": dict(zip("xyz", rng.normal(size=3))),
                "orientation_covariance": [-1.0] + [0.0] * 8})
            if i % 10 == 0:
                w.write("/joint_states", "sensor_msgs/msg/JointState", t, {"name": ["a"], "position": [np.sin(i / 100)]})
            if i % 400 == 0:
                w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": ("standing", "forward")[i // 400 % 2]})
    text = draft_profile(path)
    prof = parse_profile(tomllib.loads(text))
    modes = {s.name: s.resample for s in prof.sensors}
    assert modes == {"joint": "interp", "imu": "mean"}
    assert '# resample = "mean": a stream at >= 10x the grid rate' in text
