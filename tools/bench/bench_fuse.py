"""Benchmark: fuse a 1-hour Pepper recording, batch and streaming (rows/s, readings/s).

Usage: .venv/bin/python tools/bench/bench_fuse.py [--duration-s 3600] [--recording FILE]

Without --recording the Recording is built synthetically (joint states 50 Hz, IMU 10 Hz,
currents 10 Hz, jittered, with two dropouts) by tests/fusion/synth.py; with it, the file is
opened with `open_recording` (decoding time is not counted). Also checks streaming == batch.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from proprio_logs.fusion import fuse, fuse_streaming, write_frame  # noqa: E402
from proprio_logs.profiles import load_profile  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=3600.0)
    ap.add_argument("--recording", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    p = load_profile("pepper")
    t = time.perf_counter()
    if args.recording:
        from proprio_logs.ingest import open_recording

        rec = open_recording(args.recording, p)
    else:
        from tests.fusion.synth import pepper_like, script_annotations

        rec = pepper_like(p, args.duration_s, seed=0, jitter=0.2,
                          gaps={"joint": [(600.0, 602.0)], "imu": [(1800.0, 1801.0)]},
                          annotations=script_annotations(args.duration_s, 7.0))
    readings = sum(len(s) for s in rec.streams.values())
    print(f"recording: {readings} readings ({', '.join(f'{k} {len(s)}' for k, s in rec.streams.items())}), "
          f"built in {time.perf_counter() - t:.1f} s")
    best = float("inf")
    for _ in range(args.repeat):
        t = time.perf_counter()
        batch = fuse(rec, p)
        best = min(best, time.perf_counter() - t)
    n = len(batch)
    print(f"batch:     {n} rows x {len(batch.attributes)} attributes in {best:.3f} s "
          f"-> {n / best:,.0f} rows/s, {readings / best:,.0f} readings/s (best of {args.repeat})")
    t = time.perf_counter()
    online = fuse_streaming(rec, p)
    dt = time.perf_counter() - t
    print(f"streaming: {len(online)} rows in {dt:.3f} s -> {len(online) / dt:,.0f} rows/s, "
          f"{readings / dt:,.0f} readings/s ({1e6 * dt / readings:.1f} us per pushed reading)")
    xa, xb = batch.matrix(), online.matrix()
    exact = [bool(np.array_equal(xa[:, j], xb[:, j], equal_nan=True)) for j in range(xa.shape[1])]
    diff = float(np.nanmax(np.abs(xa - xb)))
    scale = max(float(np.nanmax(np.abs(xa))), 1.0)
    print(f"streaming vs batch: same times {np.array_equal(batch.t_ns, online.t_ns)}; bit for bit in {sum(exact)} of "
          f"{len(exact)} attributes (the rest: the IMU low-pass, summed block-wise in batch); max |diff| {diff:.3g} "
          f"({diff / scale:.2g} of the largest value); invalid rows {int((~batch.valid).sum())}; lag {batch.lag_s}")
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        write_frame(batch, Path(d) / "bench.parquet")
        print(f"write_frame: {time.perf_counter() - t:.3f} s, {(Path(d) / 'bench.parquet').stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
