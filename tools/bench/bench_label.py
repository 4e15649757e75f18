#!/usr/bin/env python3
"""Wall time, CPU time and peak RSS of `info`, `label`, `diff-control`, `view -o` on big Pepper logs.

Builds (once, cached in /tmp) two ROS 2 MCAP recordings (zstd, the chunk size and compression
of `RecordingWriter`'s defaults, `MessageEncoder`'s schemas):

  * a 1-hour Pepper recording (``--minutes``, default 60): the messages of
    sample_logs/pepper_script.mcap (a 329.9 s MuJoCo recording: /joint_states JointState 50 Hz
    with the 17 joints and 3 wheels, positions + velocities, which the physical check reads for
    wheel odometry; /joint_currents JointState 10 Hz with 20 currents; /imu/base Imu 10 Hz;
    /activity/commanded String annotations; /ground_truth/activity String 10 Hz and
    /ground_truth/twist TwistStamped 10 Hz), repeated back to back (every 329.93 s) until the
    duration is reached. Every message is decoded with rosbags' typestore, its header stamp moved
    by the same shift as its log and publish times, and re-serialised with ``serialize_cdr``, so
    the content is real robot-like motion and no timestamp repeats. About 324k messages, 32 MB.
  * a ~1 GB recording (``--hours``, default 4): 4 hours of the same plus /camera/image
    (sensor_msgs/Image, 1 Hz, 14,400 images). A 640x480 rgb8 image (921,600 bytes) a second would
    make 13 GB, so the images are 160x120 rgb8 (57,600 bytes): 14,400 x 57.6 kB = 0.83 GB plus
    0.13 GB of robot streams lands near 1 GB. The pixels are slices of one buffer from
    ``np.random`` taken at offsets that never overlap inside a chunk, so zstd cannot shrink them
    (a worst case for a reader that decompresses chunks it does not need). ``--skip-big`` skips it.

Then, in one run, each command as its own subprocess (peak RSS and CPU are the child's, from
``os.wait4``): ``proprio-logs info FILE``, ``label FILE -o /tmp/....labels.parquet --force``,
``diff-control FILE`` (exit 1 = deviations found, not an error), ``view FILE -o /tmp/....rrd
--force``, and a baseline subprocess decoding the profile's topics (and the physical check's
wheel topic) of the same file with mcap_ros2 (``iter_decoded_messages(topics=...)``, every
message consumed). Each command's wall and CPU time is reported as a ratio to that baseline
("label / mcap_ros2 = 0.xx"; the issue's target for label is <= 0.2). On the 1 GB file only
``info``, ``label`` and the baseline run (``--big-commands``). The file is read once into the
page cache before the first command. A child's peak RSS can never be below this process's own
(Linux carries the forked copy's high-water mark across exec), so this process stays lean
(building runs in a subprocess) and row "floor" (a no-op ``true``) shows that lower bound.
Steady state, as a tool in use runs: every command first runs once untimed on the shipped
sample (bytecode cached; PYTHONDONTWRITEBYTECODE is dropped from the children's environment),
then each runs ``--repeat`` times (default 3) in turn and its least wall time is kept. Usage:

    .venv/bin/python tools/bench/bench_label.py [--minutes 60] [--hours 4] [--skip-big] [--repeat 3]
        [--commands info,label,diff-control,view,mcap_ros2] [--json /tmp/bench_label.json]
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import resource
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_script.mcap"
CACHE_VERSION = "v1"  # bump when the generated content changes
IMAGE_TOPIC = "/camera/image"
IMAGE_W, IMAGE_H = 160, 120  # rgb8: 57,600 bytes per image (see the docstring)
COMMANDS = ("info", "label", "diff-control", "view", "mcap_ros2")
BASELINE = "mcap_ros2"
TOPICS: list[str] = []  # baseline_topics(), filled in by main() from a subprocess

BASELINE_CODE = """
import sys
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
n = 0
with open(sys.argv[1], "rb") as f:
    for _s, _c, _m, _msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
            topics=sys.argv[2:]):
        n += 1
print(n, "messages decoded")
"""


# ---------------------------------------------------------------- building the recordings
def _load_sample() -> tuple[list[tuple[str, str, int, int, object]], int, int]:
    """The sample's messages decoded: [(topic, msgtype, log_ns, publish_ns, msg)], start, period."""
    from mcap.reader import make_reader

    from proprio_logs.writers import MessageEncoder

    ts = MessageEncoder("cdr").typestore
    msgs = []
    with SAMPLE.open("rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        for schema, channel, m in reader.iter_messages(log_time_order=True):
            msgs.append((channel.topic, schema.name, m.log_time, m.publish_time, ts.deserialize_cdr(m.data, schema.name)))
    start = stats.message_start_time
    # one 50 Hz step after the last message: /joint_states continues without a gap at each seam
    period = stats.message_end_time - start + 20_000_000
    period = -(-period // 1_000_000) * 1_000_000
    return msgs, start, period


def generate(path: Path, seconds: float, camera: bool) -> dict:
    """Write the recording (to ``path`` via a temporary name); returns size, messages, build time."""
    import numpy as np
    from mcap.writer import CompressionType, Writer

    from proprio_logs.writers import MessageEncoder, RecordingWriter

    t_build = time.perf_counter()
    defaults = inspect.signature(RecordingWriter.__init__).parameters
    chunk_size = defaults["chunk_size"].default
    compression = CompressionType[defaults["compression"].default.upper()]
    enc = MessageEncoder("cdr")
    ts = enc.typestore
    msgs, start, period = _load_sample()
    end = start + int(seconds * 1e9)
    pool = np.random.default_rng(0).integers(0, 256, 16 << 20, dtype=np.uint8) if camera else None
    img_bytes = IMAGE_W * IMAGE_H * 3
    tmp = path.with_name(path.name + ".part")
    n = 0
    with tmp.open("wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=compression)
        w.start(profile="ros2", library="proprio-logs bench_label")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        seqs: dict[str, int] = {}

        def channel(topic: str, msgtype: str) -> int:
            if topic not in channels:
                if msgtype not in schemas:
                    name, encoding, data = enc.schema(msgtype)
                    schemas[msgtype] = w.register_schema(name=name, encoding=encoding, data=data)
                channels[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=schemas[msgtype])
            return channels[topic]

        def add(topic: str, msgtype: str, log_ns: int, pub_ns: int, data: bytes) -> None:
            nonlocal n
            seq = seqs.get(topic, 0)
            seqs[topic] = seq + 1
            w.add_message(channel_id=channel(topic, msgtype), log_time=log_ns, publish_time=pub_ns, sequence=seq, data=data)
            n += 1

        next_img, img_i = start, 0
        rep = 0
        done = False
        while not done:
            shift = rep * period
            for topic, msgtype, log_ns, pub_ns, msg in msgs:
                log_ns += shift
                if log_ns >= end:
                    done = True
                    break
                while camera and next_img + 30_000_000 <= log_ns:
                    off = (img_i * 1_000_003) % (len(pool) - img_bytes)
                    data = enc.encode("sensor_msgs/msg/Image", {
                        "header": {"stamp": {"sec": next_img // 1_000_000_000, "nanosec": next_img % 1_000_000_000},
                                   "frame_id": "camera"},
                        "height": IMAGE_H, "width": IMAGE_W, "encoding": "rgb8", "is_bigendian": 0,
                        "step": IMAGE_W * 3, "data": pool[off:off + img_bytes]})
                    add(IMAGE_TOPIC, "sensor_msgs/msg/Image", next_img + 30_000_000, next_img + 30_000_000, data)
                    next_img += 1_000_000_000
                    img_i += 1
                header = getattr(msg, "header", None)
                if header is not None:
                    stamp = header.stamp
                    orig = stamp.sec, stamp.nanosec
                    t = orig[0] * 1_000_000_000 + orig[1] + shift
                    stamp.sec, stamp.nanosec = t // 1_000_000_000, t % 1_000_000_000
                    data = bytes(ts.serialize_cdr(msg, msgtype))
                    stamp.sec, stamp.nanosec = orig
                else:
                    data = bytes(ts.serialize_cdr(msg, msgtype))
                add(topic, msgtype, log_ns, pub_ns + shift, data)
            rep += 1
        w.finish()
    os.replace(tmp, path)
    info = {"path": str(path), "bytes": path.stat().st_size, "messages": n, "seconds": seconds,
            "camera": camera, "build_s": round(time.perf_counter() - t_build, 2)}
    print(f"built {path}: {info['bytes'] / 1e6:,.1f} MB, {n:,} messages, {seconds / 3600:.2f} h"
          f"{f', {img_i:,} images {IMAGE_W}x{IMAGE_H} rgb8' if camera else ''} in {info['build_s']:.1f} s", flush=True)
    return info


def recording(seconds: float, camera: bool) -> dict:
    """The cached recording (built when missing, in a subprocess: see `main`)."""
    tag = f"{seconds / 60:g}min" + ("_camera" if camera else "")
    path = Path(f"/tmp/proprio_bench_label_{CACHE_VERSION}_pepper_{tag}.mcap")
    meta = path.with_suffix(".json")
    if path.exists() and meta.exists():
        info = json.loads(meta.read_text())
        print(f"cached {path}: {info['bytes'] / 1e6:,.1f} MB, {info['messages']:,} messages "
              f"(built in {info['build_s']:.1f} s)", flush=True)
        return info
    subprocess.run([sys.executable, __file__, "--_build", str(path), str(seconds), str(int(camera))], check=True)
    return json.loads(meta.read_text())


# ---------------------------------------------------------------- measuring
def baseline_topics() -> list[str]:
    """The shipped pepper profile's topics, its annotation topic and the physical check's wheel topic."""
    from proprio_logs.analyze.physical import wheel_joints
    from proprio_logs.profiles import load_profile

    profile = load_profile("pepper")
    topics = [s.topic for s in profile.sensors]
    if profile.annotation is not None:
        topics.append(profile.annotation.topic)
    wheels = wheel_joints(profile)
    if wheels is not None:
        topics.append(wheels[0])
    return list(dict.fromkeys(topics))


def argv_of(command: str, path: Path, exe: str, stem: str) -> list[str]:
    if command == "info":
        return [exe, "info", str(path)]
    if command == "label":
        return [exe, "label", str(path), "-o", f"/tmp/{stem}.labels.parquet", "--force"]
    if command == "diff-control":
        return [exe, "diff-control", str(path)]
    if command == "view":
        return [exe, "view", str(path), "-o", f"/tmp/{stem}.rrd", "--force"]
    if command == "floor":
        return ["true"]
    return [sys.executable, "-c", BASELINE_CODE, str(path), *TOPICS]


CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The children's environment: an installed tool runs from cached bytecode, so a shell that
forbids writing it (PYTHONDONTWRITEBYTECODE, set on some CI machines) would time compilation."""


def warm_up(commands: list[str], exe: str, timeout: float) -> None:
    """Each command once, untimed, on the shipped sample: its modules' bytecode gets cached and
    the binaries paged in, as for a tool in use (the first run after an install is not timed)."""
    for command in commands:
        if command != "floor":
            run(command, argv_of(command, SAMPLE, exe, "proprio_bench_warmup"), "proprio_bench_warmup", timeout)


def run(command: str, argv: list[str], stem: str, timeout: float) -> dict:
    """One subprocess: wall time, user+sys CPU and peak RSS of the child (os.wait4)."""
    out, err = Path(f"/tmp/{stem}.{command}.stdout"), Path(f"/tmp/{stem}.{command}.stderr")
    with out.open("wb") as fo, err.open("wb") as fe:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=fo, stderr=fe, stdin=subprocess.DEVNULL, env=CHILD_ENV)
        timer = threading.Timer(timeout, proc.kill)
        timer.start()
        _pid, status, ru = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        timer.cancel()
    proc.returncode = os.waitstatus_to_exitcode(status)  # so Popen does not wait again
    rc = proc.returncode
    ok = rc == 0 or (command == "diff-control" and rc == 1)
    res = {"command": command, "argv": argv, "rc": rc, "ok": ok, "wall_s": round(wall, 3),
           "user_s": round(ru.ru_utime, 3), "sys_s": round(ru.ru_stime, 3),
           "cpu_s": round(ru.ru_utime + ru.ru_stime, 3), "peak_rss_mb": round(ru.ru_maxrss / 1024, 1)}
    if not ok:
        text = err.read_text(errors="replace").strip() or out.read_text(errors="replace").strip()
        res["error"] = ("killed after timeout; " if rc < 0 else "") + "\n".join(text.splitlines()[-15:])
    return res


def measure(info: dict, commands: list[str], exe: str, timeout: float, repeat: int = 1) -> list[dict]:
    """Each command ``repeat`` times in turn; per command the run of least wall time is kept
    (``walls_s`` lists them all), so a moment of load from elsewhere does not set the figure."""
    path = Path(info["path"])
    stem = path.stem
    buf = bytearray(1 << 20)  # small: this process's RSS is every child's floor (see main)
    with path.open("rb", buffering=0) as f:  # into the page cache, so no command pays for the first read
        while f.readinto(buf):
            pass
    runs: dict[str, list[dict]] = {c: [] for c in commands}
    for _ in range(repeat):
        for command in commands:
            runs[command].append(run(command, argv_of(command, path, exe, stem), stem, timeout))
    results = []
    for command in commands:
        print(f"  {command} ...", end=" ", flush=True)
        res = min(runs[command], key=lambda r: (not r["ok"], r["wall_s"]))
        res["walls_s"] = [r["wall_s"] for r in runs[command]]
        print(f"{res['wall_s']:.1f} s wall, {res['cpu_s']:.1f} s CPU, {res['peak_rss_mb']:.0f} MB"
              + ("" if res["ok"] else f"  FAILED (exit {res['rc']})"), flush=True)
        res["file"] = path.name
        res["parent_maxrss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
        results.append(res)
    base = next((r for r in results if r["command"] == BASELINE and r["ok"]), None)
    for r in results:
        if base is not None and r is not base and r["command"] != "floor":
            r["wall_vs_mcap_ros2"] = round(r["wall_s"] / base["wall_s"], 3)
            r["cpu_vs_mcap_ros2"] = round(r["cpu_s"] / base["cpu_s"], 3)
    return results


def table(infos: list[dict], results: list[dict]) -> str:
    lines = []
    for info in infos:
        name = Path(info["path"]).name
        lines.append(f"\n{name}: {info['bytes'] / 1e6:,.1f} MB, {info['messages']:,} messages, "
                     f"{info['seconds'] / 3600:.2f} h{' + camera' if info['camera'] else ''}")
        head = f"{'command':14s} {'exit':>4s} {'wall s':>8s} {'CPU s':>8s} {'peak RSS MB':>11s} " \
               f"{'wall / mcap_ros2':>16s} {'CPU / mcap_ros2':>15s}"
        lines += [head, "-" * len(head)]
        for r in (r for r in results if r["file"] == name):
            rw = f"{r['wall_vs_mcap_ros2']:.2f}" if "wall_vs_mcap_ros2" in r else "-"
            rc = f"{r['cpu_vs_mcap_ros2']:.2f}" if "cpu_vs_mcap_ros2" in r else "-"
            lines.append(f"{r['command']:14s} {r['rc']:4d} {r['wall_s']:8.2f} {r['cpu_s']:8.2f} "
                         f"{r['peak_rss_mb']:11.0f} {rw:>16s} {rc:>15s}")
        for r in (r for r in results if r["file"] == name):
            if "error" in r:
                lines.append(f"{r['command']} failed (exit {r['rc']}):\n    " + r["error"].replace("\n", "\n    "))
            elif "wall_vs_mcap_ros2" in r:
                lines.append(f"{r['command']} / mcap_ros2 = {r['wall_vs_mcap_ros2']:.2f} wall, "
                             f"{r['cpu_vs_mcap_ros2']:.2f} CPU")
    return "\n".join(lines)


def _commands(text: str) -> list[str]:
    names = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in names if c not in COMMANDS]
    if bad:
        raise SystemExit(f"unknown command(s) {', '.join(bad)}; choose from {', '.join(COMMANDS)}")
    names = [c for c in names if c != "floor"]
    return names


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0, help="duration of the small recording (default 60)")
    ap.add_argument("--hours", type=float, default=4.0, help="duration of the big (camera) recording (default 4: ~1 GB)")
    ap.add_argument("--skip-big", action="store_true", help="skip the big recording")
    ap.add_argument("--commands", default=",".join(COMMANDS), help=f"comma-separated subset of {','.join(COMMANDS)}")
    ap.add_argument("--big-commands", default="info,label,mcap_ros2",
                    help="commands on the big recording (also filtered by --commands)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds before a command is killed")
    ap.add_argument("--json", type=Path, help="write the results as JSON here")
    ap.add_argument("--repeat", type=int, default=3, help="runs per command; the least wall time is kept (default 3)")
    ap.add_argument("--_build", nargs=3, help=argparse.SUPPRESS)
    ap.add_argument("--_topics", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args._build:  # the build runs in a subprocess: see below
        path, seconds, camera = Path(args._build[0]), float(args._build[1]), bool(int(args._build[2]))
        info = generate(path, seconds, camera)
        path.with_suffix(".json").write_text(json.dumps(info))
        return
    if args._topics:
        print(json.dumps(baseline_topics()))
        return
    # A child's ru_maxrss starts at its parent's RSS (Linux keeps the high-water mark of the
    # forked copy across exec), so this process stays small: no numpy, no proprio_logs; building
    # and the profile's topics run in subprocesses, and a no-op child shows the floor.
    commands = _commands(args.commands)
    big_commands = [c for c in commands if c in _commands(args.big_commands)]
    exe = str(Path(sys.executable).with_name("proprio-logs"))
    if not Path(exe).exists():
        exe = shutil.which("proprio-logs") or exe
    TOPICS[:] = json.loads(subprocess.run([sys.executable, __file__, "--_topics"], check=True,
                                          capture_output=True, text=True).stdout)
    # the baseline first (the file is read into the page cache before any command); "floor": a
    # no-op child (`true`), the peak RSS every child starts from
    commands = ["floor", *commands]
    big_commands = ["floor", *big_commands]
    order = sorted(commands, key=lambda c: c != BASELINE)
    big_order = sorted(big_commands, key=lambda c: c != BASELINE)

    infos, results = [], []
    small = recording(args.minutes * 60, camera=False)
    infos.append(small)
    big = None if args.skip_big else recording(args.hours * 3600, camera=True)
    warm_up(order, exe, args.timeout)
    print(f"measuring {Path(small['path']).name} (best of {args.repeat})", flush=True)
    results += measure(small, order, exe, args.timeout, args.repeat)
    if big is not None:
        infos.append(big)
        print(f"measuring {Path(big['path']).name} (best of {args.repeat})", flush=True)
        results += measure(big, big_order, exe, args.timeout, args.repeat)
    print(table(infos, results))
    if args.json:
        args.json.write_text(json.dumps({"cpus": os.cpu_count(), "recordings": infos, "results": results,
                                         "baseline_topics": TOPICS}, indent=2))
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
