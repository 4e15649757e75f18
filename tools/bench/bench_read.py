"""Reading speed: our reader vs mcap_ros2's decoder vs rosbags' deserialize_cdr, same file.

Generates (once, cached) a 1-hour ROS 2 MCAP: /joint_states at 50 Hz with 20 joint names and
/imu/base at 10 Hz (216,000 messages), then in one run:
  1. proprio_logs.ingest.open_recording -> JointState + Imu numpy arrays (what the stages use);
  2. mcap's indexed reader + mcap_ros2's DecoderFactory, decode only;
  3. mcap's indexed reader + rosbags' Typestore.deserialize_cdr, decode only;
  4. mcap's iter_messages without decoding (the ceiling of per-message Python).
Prints messages per second and the ratios. Usage:
    .venv/bin/python tools/bench/bench_read.py [--minutes 60] [--file /tmp/bench_1h.mcap]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

T0 = 1_700_000_000_000_000_000
NAMES = [f"joint_{i:02d}" for i in range(20)]


def generate(path: Path, minutes: float) -> None:
    from proprio_logs.export.bagwriter import RecordingWriter

    rng = np.random.default_rng(0)
    n = int(minutes * 60 * 50)
    start = time.perf_counter()
    with RecordingWriter(path) as w:
        for i in range(n):
            t = T0 + i * 20_000_000
            w.write("/joint_states", "sensor_msgs/msg/JointState", t,
                    {"name": NAMES, "position": rng.normal(size=20), "velocity": rng.normal(size=20),
                     "effort": rng.normal(size=20)}, log_time_ns=t + 300_000)
            if i % 5 == 0:
                v = rng.normal(size=9)
                w.write("/imu/base", "sensor_msgs/msg/Imu", t, {
                    "angular_velocity": dict(zip("xyz", v[:3])), "linear_acceleration": dict(zip("xyz", v[3:6])),
                    "orientation": {"w": 1.0, "x": v[6] * 0.01, "y": v[7] * 0.01, "z": v[8] * 0.01}},
                    log_time_ns=t + 200_000)
    print(f"generated {path} ({path.stat().st_size / 1e6:.1f} MB, {n + (n + 4) // 5} messages) "
          f"in {time.perf_counter() - start:.1f} s")


def bench_ours(path: Path) -> tuple[int, float]:
    from proprio_logs.ingest import open_recording
    from proprio_logs.profiles import parse_profile

    profile = parse_profile({
        "name": "bench", "rate_hz": 10, "classes": ["a", "b"], "sensors": [
            {"name": "joint", "kind": "joint_state", "topic": "/joint_states", "field": "position",
             "names": NAMES, "lo": [-5.0] * 20, "hi": [5.0] * 20},
            {"name": "imu", "kind": "imu", "topic": "/imu/base", "outputs": [
                {"field": "angular_velocity", "name": "W"},
                {"field": "linear_acceleration", "name": "A"},
                {"field": "orientation", "name": "Q"}]},
        ]})
    start = time.perf_counter()
    rec = open_recording(path, profile)
    dt = time.perf_counter() - start
    assert rec.streams["joint"].values.shape == (len(rec.streams["joint"]), 20)
    return len(rec.streams["joint"]) + len(rec.streams["imu"]), dt


def bench_mcap_ros2(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    start = time.perf_counter()
    n = 0
    with path.open("rb") as f:
        for _s, _c, _m, _msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/joint_states", "/imu/base"]):
            n += 1
    return n, time.perf_counter() - start


def bench_rosbags(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    start = time.perf_counter()
    n = 0
    with path.open("rb") as f:
        for schema, _c, m in make_reader(f).iter_messages(topics=["/joint_states", "/imu/base"]):
            store.deserialize_cdr(m.data, schema.name)
            n += 1
    return n, time.perf_counter() - start


def bench_raw(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader

    start = time.perf_counter()
    n = 0
    with path.open("rb") as f:
        for _ in make_reader(f).iter_messages(topics=["/joint_states", "/imu/base"]):
            n += 1
    return n, time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--file", type=Path, default=Path("/tmp/proprio_bench_read.mcap"))
    args = ap.parse_args()
    if not args.file.exists():
        generate(args.file, args.minutes)
    results = {}
    for name, fn in (("proprio-logs open_recording (arrays)", bench_ours),
                     ("mcap_ros2 DecoderFactory (decode only)", bench_mcap_ros2),
                     ("rosbags deserialize_cdr (decode only)", bench_rosbags),
                     ("mcap iter_messages (no decoding)", bench_raw)):
        n, dt = fn(args.file)
        results[name] = n / dt
        print(f"{name:42s} {n:8d} msgs  {dt:7.2f} s  {n / dt:10,.0f} msg/s")
    ours = results["proprio-logs open_recording (arrays)"]
    print(f"ratio ours / mcap_ros2 = {ours / results['mcap_ros2 DecoderFactory (decode only)']:.2f}")
    print(f"ratio ours / rosbags   = {ours / results['rosbags deserialize_cdr (decode only)']:.2f}")
    print(f"ratio ours / raw       = {ours / results['mcap iter_messages (no decoding)']:.2f}")


if __name__ == "__main__":
    main()
