#!/usr/bin/env python3
"""How long the Rerun export of a large recording takes (issue: "an hour ... exports in seconds").

    .venv/bin/python tools/bench/bench_view.py [--minutes 60] [--render]

Builds, in memory, one hour of a Pepper recording: the profile's 50 fused attributes at 10 Hz
(36 000 steps) with predictions over 7 classes and 120 deviations, plus the raw streams at
realistic rates (17 joint positions and 20 motor currents at 50 Hz, 10 IMU fields at 100 Hz:
about 1 M rows, 10 M values). Times the whole ``save_rrd`` (data + blueprint into an .rrd) and
prints the file size; ``--render`` then opens the file in the headless viewer (tools/screenshot.py)
and lists any view that reported an error.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import polars as pl

from proprio_logs.profiles import load_profile
from proprio_logs.types import Annotations, Deviation, FusedFrame, Predictions, Recording, RecordingMeta, Stream

T0 = 1_765_000_000_000_000_000


def _stream(name: str, fields: tuple[str, ...], rate: float, seconds: float, rng: np.random.Generator) -> Stream:
    n = int(seconds * rate)
    t = T0 + np.arange(n, dtype=np.int64) * round(1e9 / rate) + rng.integers(0, 2_000_000, n)
    t = np.sort(t)
    v = np.cumsum(rng.normal(0, 0.01, (n, len(fields))), axis=0)
    return Stream(name, f"/{name}", "bench", t, v, fields)


def build(minutes: float) -> tuple[Recording, FusedFrame, Predictions, list[Deviation]]:
    rng = np.random.default_rng(0)
    prof = load_profile("pepper")
    s = minutes * 60
    rates = {"joint": 50.0, "current": 50.0, "imu": 100.0}
    streams = {x.name: _stream(x.name, x.raw_fields, rates.get(x.name, 50.0), s, rng) for x in prof.sensors}
    cls = prof.classes
    seg = 10.0
    ann_t = T0 + (np.arange(int(s / seg), dtype=np.int64) * int(seg * 1e9))
    ann = Annotations(ann_t, tuple(cls[i % len(cls)] for i in range(len(ann_t))), "/activity/commanded")
    rec = Recording(streams, ann, RecordingMeta(path=Path("bench.mcap"), format="mcap", start_ns=T0, end_ns=T0 + int(s * 1e9)))
    t = T0 + np.arange(int(s * prof.rate_hz), dtype=np.int64) * round(1e9 / prof.rate_hz)
    n = len(t)
    x = rng.random((n, len(prof.attributes)))
    cmd = [cls[(i // int(seg * prof.rate_hz)) % len(cls)] for i in range(n)]
    df = pl.DataFrame({"t_ns": t, **{a: x[:, j] for j, a in enumerate(prof.attributes)}, "valid": np.ones(n, bool), "commanded": cmd, "near_transition": np.zeros(n, bool)})
    frame = FusedFrame(df, prof.attributes, prof.rate_hz, prof.name, prof.hash)
    proba = rng.dirichlet(np.ones(len(cls)) * 0.3, n).astype(np.float32)
    pred = Predictions(t, cls, proba, np.ones(n, bool), tuple(cmd), "bench")
    starts = np.sort(rng.choice(np.arange(0, n - 40, 30), 120, replace=False))
    devs = [Deviation(int(t[i]), int(t[i + 20]), cmd[i], "left", 0.8, "interference", ("left",)) for i in starts]
    return rec, frame, pred, devs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--render", action="store_true", help="also render it headless and check the views")
    a = ap.parse_args()
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    t_build = time.perf_counter()
    rec, frame, pred, devs = build(a.minutes)
    rows = sum(len(s) for s in rec.streams.values())
    vals = sum(s.values.size for s in rec.streams.values())
    print(f"built {a.minutes:g} min: {len(frame)} steps x {len(frame.attributes)} attributes, "
          f"raw {rows:,} rows / {vals:,} values ({time.perf_counter() - t_build:.1f} s)")
    from proprio_logs.export.viewer import save_rrd

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "bench.rrd"
        t1 = time.perf_counter()
        save_rrd(out, rec, frame, pred, devs)
        dt = time.perf_counter() - t1
        print(f"save_rrd: {dt:.2f} s, {out.stat().st_size / 1e6:.1f} MB")
        if a.render:
            sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
            from screenshot import screenshot

            t2 = time.perf_counter()
            shot = screenshot(out, time_s=60.0, timeout_s=180.0)
            bad = {k: v for k, v in shot.reports.items() if v}
            print(f"render: {time.perf_counter() - t2:.1f} s, {len(shot.views)} views, problems: {bad or 'none'}")
            (Path(d).parent / "bench_view.png").write_bytes(shot.png)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
