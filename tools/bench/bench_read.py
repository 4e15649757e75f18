"""Reading speed: our columnar reader against every peer, on the same file, in one run.

Generates (once, cached) a 1-hour ROS 2 MCAP: /joint_states at 50 Hz with 20 joint names and
/imu/base at 10 Hz (216,000 messages), then in one run (CPU time of this process):
  1. proprio_logs.ingest.open_recording -> JointState + Imu numpy arrays (the fast path);
  2. the same with fast_path=False (every message through the library decoder);
  3. mcap's indexed reader + mcap_ros2's DecoderFactory, decode only;
  4. mcap's indexed reader + rosbags' Typestore.deserialize_cdr, decode only;
  5. roboto-mcap-codec (Rust, one channel into Arrow), if installed, both topics' fields;
  6. mcap's iter_messages without decoding (the ceiling of per-message Python);
  7. zstd decompression of every chunk (the floor under any reader of this file).
Prints messages per second and the ratios. ``--formats`` instead writes the same content for
``--minutes`` (default there: 10) as a ROS 1 ``.bag``, a rosbag2 sqlite3 folder and a ROS 1 MCAP
and compares our fast path with our library path on each (the bag readers' own iteration is then
the ceiling). Usage:
    .venv/bin/python tools/bench/bench_read.py [--minutes 60] [--file /tmp/bench_1h.mcap] [--repeat 3] [--formats]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

T0 = 1_700_000_000_000_000_000
NAMES = [f"joint_{i:02d}" for i in range(20)]


def generate(path: Path, minutes: float, fmt: str | None = None) -> None:
    from proprio_logs.writers import RecordingWriter

    rng = np.random.default_rng(0)
    n = int(minutes * 60 * 50)
    start = clock()
    with RecordingWriter(path, **({"format": fmt} if fmt else {})) as w:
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
    size = sum(f.stat().st_size for f in path.rglob("*")) if path.is_dir() else path.stat().st_size
    print(f"generated {path} ({size / 1e6:.1f} MB, {n + (n + 4) // 5} messages) "
          f"in {clock() - start:.1f} s")


def clock() -> float:
    return time.process_time()


def bench_ours(path: Path, fast_path: bool = True) -> tuple[int, float]:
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
    start = clock()
    rec = open_recording(path, profile, fast_path=fast_path)
    dt = clock() - start
    assert rec.streams["joint"].values.shape == (len(rec.streams["joint"]), 20)
    return len(rec.streams["joint"]) + len(rec.streams["imu"]), dt


def bench_mcap_ros2(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    start = clock()
    n = 0
    with path.open("rb") as f:
        for _s, _c, _m, _msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=["/joint_states", "/imu/base"]):
            n += 1
    return n, clock() - start


def bench_rosbags(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    start = clock()
    n = 0
    with path.open("rb") as f:
        for schema, _c, m in make_reader(f).iter_messages(topics=["/joint_states", "/imu/base"]):
            store.deserialize_cdr(m.data, schema.name)
            n += 1
    return n, clock() - start


def bench_raw(path: Path) -> tuple[int, float]:
    from mcap.reader import make_reader

    start = clock()
    n = 0
    with path.open("rb") as f:
        for _ in make_reader(f).iter_messages(topics=["/joint_states", "/imu/base"]):
            n += 1
    return n, clock() - start


def bench_library(path: Path) -> tuple[int, float]:
    return bench_ours(path, fast_path=False)


def bench_roboto(path: Path) -> tuple[int, float] | None:
    try:
        import mcap_codec
    except ImportError:
        return None
    start = clock()
    n = 0
    with path.open("rb") as f:
        def read_bytes(offset: int, length: int) -> bytes:
            f.seek(offset)
            return f.read(length)

        for topic, fields in (("/joint_states", [["header", "stamp"], ["name"], ["position"]]),
                              ("/imu/base", [["header", "stamp"], ["angular_velocity"], ["linear_acceleration"],
                                             ["orientation"]])):
            with mcap_codec.open_mcap_file(read_bytes, path.stat().st_size, channel=mcap_codec.TopicName(topic),
                                           projection=mcap_codec.Projection(include=fields),
                                           timestamp=mcap_codec.TimestampSource("message_log_time")) as cursor:
                for batch in cursor:
                    n += batch.num_rows
    return n, clock() - start


def bench_zstd(path: Path) -> tuple[int, float]:
    """Decompress every chunk (mcap's summary for where they are): no reader can be faster."""
    import zstandard
    from mcap.data_stream import ReadDataStream
    from mcap.reader import make_reader
    from mcap.records import Chunk

    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
        n = sum(summary.statistics.channel_message_counts.values())
        start = clock()
        dec = zstandard.ZstdDecompressor()
        for ci in summary.chunk_indexes:
            f.seek(ci.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(f))
            dec.decompress(chunk.data, max_output_size=chunk.uncompressed_size)
        return n, clock() - start


def bench_formats(minutes: float, repeat: int) -> None:
    """Fast path against library path on the bag formats and ROS 1 MCAP (same content)."""
    for fmt, suffix in (("bag", ".bag"), ("rosbag2", ""), ("mcap-ros1", ".mcap")):
        path = Path(f"/tmp/proprio_bench_read_{minutes:g}min_{fmt}{suffix}")
        if not path.exists():
            generate(path, minutes, fmt)
        fast = min((bench_ours(path) for _ in range(repeat)), key=lambda r: r[1])
        lib = min((bench_library(path) for _ in range(repeat)), key=lambda r: r[1])
        print(f"{fmt:10s} {fast[0]:8d} msgs  fast {fast[1]:6.2f} s CPU  library {lib[1]:6.2f} s  "
              f"-> {lib[1] / fast[1]:5.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=None, help="length of the generated file (60; --formats: 10)")
    ap.add_argument("--file", type=Path, default=Path("/tmp/proprio_bench_read.mcap"))
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs per reader")
    ap.add_argument("--formats", action="store_true", help="the bag formats and ROS 1 MCAP, fast vs library path")
    args = ap.parse_args()
    if args.formats:
        bench_formats(args.minutes or 10.0, args.repeat)
        return
    args.minutes = args.minutes or 60.0
    if not args.file.exists():
        generate(args.file, args.minutes)
    runs = (("proprio-logs fast path (arrays)", bench_ours),
            ("proprio-logs library path (arrays)", bench_library),
            ("mcap_ros2 DecoderFactory (decode only)", bench_mcap_ros2),
            ("rosbags deserialize_cdr (decode only)", bench_rosbags),
            ("roboto-mcap-codec (Arrow, Rust)", bench_roboto),
            ("mcap iter_messages (no decoding)", bench_raw),
            ("zstd decompression of every chunk", bench_zstd))
    results: dict[str, float] = {}
    for name, fn in runs:
        best = None
        for _ in range(args.repeat):
            got = fn(args.file)
            if got is None:
                break
            best = got if best is None or got[1] < best[1] else best
        if best is None:
            print(f"{name:42s} not installed")
            continue
        n, dt = best
        results[name] = dt
        print(f"{name:42s} {n:8d} msgs  {dt:7.2f} s CPU  {n / dt:12,.0f} msg/s")
    ours = results["proprio-logs fast path (arrays)"]
    for name, dt in results.items():
        if not name.startswith("proprio-logs fast"):
            print(f"speed ours / {name.split(' (')[0]:35s} = {dt / ours:6.2f}x")


if __name__ == "__main__":
    main()
