"""Benchmark: label a fleet of 200 recordings with 1 and 2 local workers and on a local Ray cluster.

Usage: .venv/bin/python tools/bench/bench_fleet.py [--n 200] [--workdir DIR] [--sources FILE ...]

The fleet is ``--n`` byte-identical copies of ``sample_logs/*.mcap`` taken in turn (four robots'
recordings, 20 s to 335 s). Times are not shifted: labels depend only on times relative to each
recording's start, so a copy is labelled exactly like its original (the script checks that the
three runs give the same rows). Each run writes its own dataset; wall time covers the whole
`run_fleet` call (worker start-up included); the Ray cluster (``ray.init(num_cpus=2)``) is started
before its timed run and stopped with ``ray.shutdown()`` afterwards.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

import polars as pl  # noqa: E402

from proprio_logs.fleet import Command, JobSpec, Status, run_fleet  # noqa: E402


def make_fleet(sources: list[Path], n: int, where: Path) -> list[Path]:
    where.mkdir(parents=True, exist_ok=True)
    out = []
    for i in range(n):
        src = sources[i % len(sources)]
        dst = where / f"robot{i % 10}" / f"{i:04d}_{src.name}"
        dst.parent.mkdir(exist_ok=True)
        shutil.copyfile(src, dst)
        out.append(dst)
    return out


def timed(name: str, inputs: list[Path], out: Path, **kw) -> dict:
    t = time.perf_counter()
    report = run_fleet(JobSpec(Command.LABEL, out=out), inputs, **kw)
    wall = time.perf_counter() - t
    assert all(r.status == Status.OK for r in report.results), [r.error for r in report.failed][:3]
    messages = sum(r.messages for r in report.results)
    hours = sum(r.duration_s or 0 for r in report.results) / 3600
    return {"run": name, "wall_s": wall, "rec_per_s": len(inputs) / wall, "msg_per_s": messages / wall,
            "hours": hours, "workers": len({r.worker for r in report.results})}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--sources", type=Path, nargs="*", default=sorted((ROOT / "sample_logs").glob("*.mcap")))
    args = ap.parse_args()
    work = args.workdir or Path(tempfile.mkdtemp(prefix="bench_fleet."))
    inputs = make_fleet(list(args.sources), args.n, work / "fleet")
    print(f"{len(inputs)} recordings ({', '.join(s.name for s in args.sources)} in turn) in {work}; "
          f"{os.cpu_count()} cores", flush=True)
    rows = [timed("1 worker", inputs, work / "out1", workers=1)]
    print(rows[-1], flush=True)
    rows.append(timed("2 workers", inputs, work / "out2", workers=2))
    print(rows[-1], flush=True)
    import ray

    t = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    start = time.perf_counter() - t
    try:
        rows.append(timed("Ray, local cluster, 2 CPUs", inputs, work / "out_ray", ray="auto"))
    finally:
        ray.shutdown()
    rows[-1]["cluster_start_s"] = start
    print(rows[-1], flush=True)
    data = [pl.scan_parquet(f"{work / d}/recording=*/*.parquet", hive_partitioning=True,
                            missing_columns="insert", extra_columns="ignore").collect().sort("recording", "t_ns")
            for d in ("out1", "out2", "out_ray")]
    assert data[0].equals(data[1]) and data[0].equals(data[2]), "the three runs differ"
    base = rows[0]["wall_s"]
    print(f"\n{len(inputs)} recordings, {rows[0]['hours']:.1f} h of recording, {data[0].height} labelled steps "
          "(identical in all runs)")
    print(f"{'run':30} {'wall s':>8} {'rec/s':>7} {'msg/s':>9} {'speed-up':>9}")
    for r in rows:
        print(f"{r['run']:30} {r['wall_s']:8.1f} {r['rec_per_s']:7.2f} {r['msg_per_s']:9.0f} {base / r['wall_s']:8.2f}x")
    print(f"(Ray cluster start-up, not in its wall time: {rows[-1]['cluster_start_s']:.1f} s)")
    if args.workdir is None:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
