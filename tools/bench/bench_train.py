#!/usr/bin/env python3
"""Where `train` spends its time, before and after issue 13 point 12, on the same recordings in one run.

Simulates (once, cached in --cache) Pepper `script` recordings by seed, holds the last --val of
them out, and trains each kind twice on the same split:

- before: the previous settings: batch 100, torch's own dropout masks, every planned epoch run
  (no early stop);
- after: today's defaults: the kind's batch (`kinds.ModelKind.batch_size`), numpy-drawn dropout masks
  (`models.Dropout`), early stop after `patience` epochs without a validation gain.

Per run: seconds reading+fusing, cutting windows, epochs (count, best, s/epoch), validation,
training statistics, ONNX export, total; and the held-out accuracy of the kept epoch. Then one
short run per kind with 1 and 2 torch threads (s/epoch), and the recordings read by 1 and by
2 processes (`api.load_frames(workers=)`, 3 passes over them). The machine's other load moves every
figure: compare the ratios within one run.

    .venv/bin/python tools/bench/bench_train.py [--recordings 8] [--val 2] [--kinds tcn,lstm-ref]
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def _torch_dropout():
    """`models.seed_dropout` as a no-op: every `models.Dropout` falls back to torch's masks."""
    from proprio_logs.learn import models

    saved = models.seed_dropout
    models.seed_dropout = lambda net, seed: None
    try:
        yield
    finally:
        models.seed_dropout = saved


def _recordings(cache: Path, n: int) -> list[Path]:
    from proprio_logs.sim import simulate

    cache.mkdir(parents=True, exist_ok=True)
    out = []
    for seed in range(3000, 3000 + n):
        p = cache / f"pepper-{seed}.mcap"
        if not p.exists():
            simulate("pepper", "script", seed, p)
        out.append(p)
    return out


def _run(paths, val_paths, profile, kind: str, *, before: bool, epochs: int | None) -> dict:
    from proprio_logs.api import load_frames
    from proprio_logs.learn.artifact import to_onnx_bytes
    from proprio_logs.learn.train import train

    t0 = time.perf_counter()
    frames = load_frames(paths, profile)
    val = load_frames(val_paths, profile)
    read = time.perf_counter() - t0
    kw = {"batch_size": 100, "patience": 0} if before else {}
    t1 = time.perf_counter()
    if before:
        with _torch_dropout():
            res = train(frames, profile, kind=kind, val_frames=val, epochs=epochs, seed=0, **kw)
    else:
        res = train(frames, profile, kind=kind, val_frames=val, epochs=epochs, seed=0, **kw)
    t2 = time.perf_counter()
    to_onnx_bytes(res.model, res.metadata, res.stats)
    export = time.perf_counter() - t2
    t = res.timings
    return {
        "read": read, "windows": t["windows"], "epochs": t["epochs"], "validation": t["validation"], "stats": t["stats"],
        "export": export, "total": read + (t2 - t1) + export, "n": len(res.history), "best": res.best_epoch,
        "per_epoch": t["epochs"] / max(len(res.history), 1), "val_acc": res.metadata.metrics.get("val_accuracy"),
        "windows_n": res.n_train,
    }


def _per_epoch(frames, profile, kind: str, threads: int) -> float:
    from proprio_logs.learn.train import train

    res = train(frames, profile, kind=kind, epochs=2, seed=0, threads=threads)
    return min(h.seconds for h in res.history)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=8, help="simulated 5-min recordings in all")
    ap.add_argument("--val", type=int, default=2, help="of them held out for validation")
    ap.add_argument("--kinds", default="tcn,lstm-ref")
    ap.add_argument("--epochs", type=int, default=None, help="planned epochs (default: the kind's)")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/proprio-bench-train"))
    ap.add_argument("--no-threads", action="store_true", help="skip the 1 vs 2 threads runs")
    args = ap.parse_args()

    from rich.console import Console
    from rich.table import Table

    from proprio_logs.api import load_frames
    from proprio_logs.profiles import load_profile

    profile = load_profile("pepper")
    paths = _recordings(args.cache, args.recordings)
    train_paths, val_paths = paths[: -args.val], paths[-args.val :]
    cols = ("kind", "run", "read+fuse s", "windows s", "epochs (best)", "s/epoch", "epochs s", "of which validation s",
            "statistics s", "ONNX s", "total s", "held-out acc %")
    table = Table(title=f"train on {len(train_paths)} simulated Pepper scripts (~5 min each), validation {len(val_paths)}")
    for c in cols:
        table.add_column(c, justify="left" if c in ("kind", "run") else "right")
    for kind in args.kinds.split(","):
        runs = {name: _run(train_paths, val_paths, profile, kind, before=name == "before", epochs=args.epochs) for name in ("before", "after")}
        for name, r in runs.items():
            table.add_row(kind, name, f"{r['read']:.1f}", f"{r['windows']:.1f}", f"{r['n']} ({r['best']})", f"{r['per_epoch']:.2f}",
                          f"{r['epochs']:.1f}", f"{r['validation']:.1f}", f"{r['stats']:.1f}", f"{r['export']:.1f}", f"{r['total']:.1f}",
                          f"{100 * r['val_acc']:.2f}")
        b, a = runs["before"], runs["after"]
        table.add_row(kind, "before/after", "", "", "", f"{b['per_epoch'] / a['per_epoch']:.2f}x",
                      f"{b['epochs'] / a['epochs']:.2f}x", "", "", "", f"[bold]{b['total'] / a['total']:.2f}x", "")
        table.add_section()
    console = Console(width=200)
    console.print(table)
    if not args.no_threads:
        frames = load_frames(train_paths, profile)
        t = Table(title="torch threads (today's defaults otherwise), best of 2 epochs")
        for c in ("kind", "1 thread s/epoch", "2 threads s/epoch", "2 threads / 1"):
            t.add_column(c, justify="right")
        for kind in args.kinds.split(","):
            one, two = _per_epoch(frames, profile, kind, 1), _per_epoch(frames, profile, kind, 2)
            t.add_row(kind, f"{one:.2f}", f"{two:.2f}", f"{two / one:.2f}x")
        console.print(t)
        t = Table(title=f"reading+fusing {3 * len(paths)} files (each recording 3 times)")
        for c in ("1 process s", "2 processes s", "2 / 1"):
            t.add_column(c, justify="right")
        secs = []
        for w in (1, 2):
            t0 = time.perf_counter()
            load_frames(paths * 3, profile, workers=w)
            secs.append(time.perf_counter() - t0)
        t.add_row(f"{secs[0]:.1f}", f"{secs[1]:.1f}", f"{secs[1] / secs[0]:.2f}x")
        console.print(t)


if __name__ == "__main__":
    main()
