"""Damage recordings the way a file system or a dying robot does, and check every answer.

Each mutant of a seed file (truncation, byte flips, two ranges swapped, a length-like field set
huge, a slice duplicated) is read with ``inspect`` and ``open_recording``. An outcome is
- ``ok``: read; for a truncation, its raw messages must be a subset of the seed's;
- ``error``: a `ProprioLogsError` that says what is wrong (the CLI's one line and exit 2), never
  "this is a bug" nor an empty reason;
- ``bug``: anything else (a traceback in the CLI), an ok truncation that invented messages, or a
  read slower than `SLOW_S` (a hang, or near one).

Usage (a longer, nightly-style run than the CI test's):
    .venv/bin/python tools/fuzz.py --minutes 10 [--seed 0] [--json out.json] [FILE_OR_BAG ...]
Without files it fuzzes the sample logs, a small generated recording in every format, and the
real bags under ../shared/realbags where they exist.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import shutil
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

SLOW_S = 20.0
"""A mutant whose reading takes longer than this counts as a bug: damage must not mean a hang."""

KINDS = ("truncate", "flip", "swap", "huge_length", "duplicate")


def mutate(data: bytes, kind: str, rng: random.Random) -> bytes:
    """One damaged copy of ``data``."""
    n = len(data)
    if n < 2:
        return data[:0]
    b = bytearray(data)
    if kind == "truncate":
        return bytes(b[: rng.randrange(1, n)])
    if kind == "flip":
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(n)] = rng.randrange(256)
        return bytes(b)
    if kind == "swap":
        w = rng.randint(1, max(1, n // 8))
        i, j = rng.randrange(n - w + 1), rng.randrange(n - w + 1)
        b[i : i + w], b[j : j + w] = data[j : j + w], data[i : i + w]
        return bytes(b)
    if kind == "huge_length":
        i = rng.randrange(max(1, n - 8))
        b[i : i + 8] = rng.choice([(1 << 60).to_bytes(8, "little"), b"\xff" * 8, (1 << 31).to_bytes(8, "little")])
        return bytes(b[:n])
    if kind == "duplicate":
        i = rng.randrange(n)
        j = min(n, i + rng.randint(1, max(1, n // 4)))
        return bytes(b[:j] + b[i:j] + b[j:])
    raise ValueError(kind)


def _messages(path: Path) -> Counter:
    from proprio_logs.ingest import messages

    return Counter((m.topic, m.log_time_ns, m.data) for m in messages(path))


def check(path: Path, kind: str, original: Counter | None) -> tuple[str, str]:
    """(outcome, detail) of reading one mutant."""
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.ingest import inspect, open_recording

    try:
        inspect(path)
        open_recording(path, "pepper")
    except ProprioLogsError as err:
        from proprio_logs.cli._common import one_line

        text = one_line(err)  # what the CLI prints
        if not text or "bug" in text.lower() or re.search(r"\(\)(;|\.|,|$)", text):  # an empty reason
            return "bug", f"unclear error: {text!r}"
        return "error", type(err).__name__
    except Exception as err:  # noqa: BLE001 (what the fuzzer is for)
        return "bug", f"{type(err).__name__}: {err}"
    if kind == "truncate" and original is not None:
        try:
            got = _messages(path)
        except ProprioLogsError:
            return "error", "raw read refused"
        except Exception as err:  # noqa: BLE001
            return "bug", f"raw read: {type(err).__name__}: {err}"
        if got - original:
            return "bug", f"{sum((got - original).values())} messages the seed never had"
    return "ok", ""


def _target(seed: Path, workdir: Path) -> tuple[Path, Path, Callable[[bytes], None]]:
    """Where a mutant goes and the file inside it that is damaged (a rosbag2 folder's storage)."""
    if seed.is_dir():
        dest = workdir / seed.name
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(seed, dest)
        inner = sorted(p for p in dest.iterdir() if p.suffix in (".db3", ".mcap"))[0]
        return dest, seed / inner.name, inner.write_bytes
    dest = workdir / f"mutant{seed.suffix}"
    return dest, seed, dest.write_bytes


def run(seeds: list[Path], *, seconds: float | None = None, count: int | None = None, seed: int = 0,
        on_result: Callable[[Path, str, str, str], None] | None = None) -> Counter:
    """Fuzz ``seeds`` round-robin until ``seconds`` pass or ``count`` mutants are read."""
    rng = random.Random(seed)
    outcomes: Counter = Counter()
    originals = {s: _messages(s) for s in seeds}
    deadline = None if seconds is None else time.monotonic() + seconds
    with tempfile.TemporaryDirectory(prefix="proprio-fuzz-") as tmp:
        k = 0
        while (count is None or k < count) and (deadline is None or time.monotonic() < deadline):
            s = seeds[k % len(seeds)]
            kind = KINDS[rng.randrange(len(KINDS))]
            path, source, write = _target(s, Path(tmp))
            write(mutate(source.read_bytes(), kind, rng))
            began = time.monotonic()
            outcome, detail = check(path, kind, originals[s])
            if outcome != "bug" and time.monotonic() - began > SLOW_S:
                outcome, detail = "bug", f"took {time.monotonic() - began:.0f} s (a hang, or near one)"
            outcomes[(kind, outcome)] += 1
            if on_result is not None:
                on_result(s, kind, outcome, detail)
            k += 1
    return outcomes


def default_seeds(workdir: Path) -> list[Path]:
    import numpy as np

    from proprio_logs.profiles import load_profile
    from proprio_logs.writers import RecordingWriter

    root = Path(__file__).resolve().parents[1]
    seeds = sorted((root / "sample_logs").glob("*.mcap"))
    prof = load_profile("pepper")
    names = list(prof.sensor("joint").names)
    rng = np.random.default_rng(0)
    for fmt, ext in (("mcap-ros2", ".mcap"), ("mcap-ros1", ".mcap"), ("mcap-json", ".mcap"),
                     ("mcap-protobuf", ".mcap"), ("bag", ".bag"), ("rosbag2", ""), ("rosbag2-mcap", "")):
        p = workdir / f"gen-{fmt}{ext}"
        kw = {"compression": "lz4"} if fmt == "mcap-ros1" else {}
        with RecordingWriter(p, format=fmt, **kw) as w:  # type: ignore[arg-type]
            for i in range(100):
                t = 1_700_000_000_000_000_000 + i * 20_000_000
                w.write("/joint_states", "sensor_msgs/msg/JointState", t, {"name": names, "position": rng.normal(size=len(names))})
                w.write("/joint_currents", "sensor_msgs/msg/JointState", t, {"name": list(prof.sensor("current").names),
                        "effort": rng.normal(size=len(prof.sensor("current").names))})
                if i % 5 == 0:
                    w.write("/imu/base", "sensor_msgs/msg/Imu", t, {"angular_velocity": {"x": 0.1, "y": 0.0, "z": 0.2},
                            "linear_acceleration": {"x": 0.0, "y": 0.1, "z": 9.8}, "orientation": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}})
                    w.write("/activity/commanded", "std_msgs/msg/String", t, {"data": "forward"})
        seeds.append(p)
    shared = root.parent / "shared" / "realbags"
    for extra in (shared / "plotjuggler" / "fake_joint_state.bag", shared / "plotjuggler" / "rosbag2_test"):
        if extra.exists():
            seeds.append(extra)
    return seeds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    bugs: list[str] = []

    def note(seed: Path, kind: str, outcome: str, detail: str) -> None:
        if outcome == "bug":
            bugs.append(f"{seed.name} {kind}: {detail}")
            print(f"BUG {seed.name} {kind}: {detail}", flush=True)

    with tempfile.TemporaryDirectory(prefix="proprio-seeds-") as tmp:
        seeds = args.files or default_seeds(Path(tmp))
        start = time.monotonic()
        outcomes = run(seeds, seconds=args.minutes * 60, seed=args.seed, on_result=note)
        took = time.monotonic() - start
    total = sum(outcomes.values())
    print(f"{total} mutants of {len(seeds)} seed files in {took:.0f} s")
    for kind in KINDS:
        row = {o: outcomes[(kind, o)] for o in ("ok", "error", "bug")}
        print(f"  {kind:12s} ok {row['ok']:5d}  error {row['error']:5d}  bug {row['bug']:5d}")
    if args.json:
        args.json.write_text(json.dumps({"mutants": total, "seeds": [str(s) for s in seeds], "seconds": took,
                                         "outcomes": {f"{k}/{o}": n for (k, o), n in outcomes.items()}, "bugs": bugs}, indent=1))
    raise SystemExit(1 if bugs else 0)


if __name__ == "__main__":
    main()
