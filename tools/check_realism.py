"""Is the simulated task hard but learnable? A quick random forest per sensor group.

Simulates 10 ``script`` recordings (seeds 0..9), fuses each onto the profile's 10 Hz grid with
the project's own reader and fusion, cuts 5-reading windows (the method's window), trains a
random forest on seeds 0..6 and scores per-timestep accuracy on seeds 7..9 against the commanded
label. With the default realism knobs "all" should land near the thesis (roughly 94-97% for
Pepper), not 100%: if it does, the simulation is too clean to be a fair test.

    .venv/bin/python tools/check_realism.py [--robot pepper|nao] [--cache DIR] [--trees 200]

Measured 2026-12-14 with the default knobs (one robot unit, 60 trees), test accuracy %, thesis figure in ():
pepper: all 97.91 (97.12), joint 93.67 (94.32), imu 89.70 (86.24), current 97.52 (94.78);
nao: all 95.27 (90.19), joint 94.85 (90.76), imu 80.96 (79.24), current 91.25 (79.75).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table
from sklearn.ensemble import RandomForestClassifier

from proprio_logs.fusion import fuse
from proprio_logs.ingest import open_recording
from proprio_logs.learn.windows import labels_at, windows
from proprio_logs.profiles import load_profile
from proprio_logs.sim import simulate

WINDOW = 5
TRAIN_SEEDS = range(0, 7)
TEST_SEEDS = range(7, 10)


def recordings(robot: str, cache: Path, console: Console) -> dict[int, Path]:
    out = {}
    for seed in (*TRAIN_SEEDS, *TEST_SEEDS):
        path = cache / f"{robot}_script_{seed}.mcap"
        if not path.exists():
            t = time.perf_counter()
            simulate(robot, "script", seed, path)
            console.print(f"simulated {path.name} in {time.perf_counter() - t:.1f} s")
        out[seed] = path
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="pepper", choices=["pepper", "nao"])
    ap.add_argument("--cache", type=Path, default=None, help="folder for the simulated recordings (reused)")
    ap.add_argument("--trees", type=int, default=200)
    args = ap.parse_args(argv)
    console = Console()
    profile = load_profile(args.robot)
    cache = args.cache or Path(tempfile.mkdtemp(prefix=f"realism-{args.robot}-"))
    cache.mkdir(parents=True, exist_ok=True)
    paths = recordings(args.robot, cache, console)
    frames = {s: fuse(open_recording(p, profile), profile) for s, p in paths.items()}

    groups = {"all": profile.attributes, **profile.attribute_groups()}
    table = Table(title=f"{args.robot}: random forest, {WINDOW}-reading windows, seeds 0-6 train / 7-9 test")
    table.add_column("sensor group")
    table.add_column("attributes", justify="right")
    table.add_column("test accuracy %", justify="right")
    table.add_column("train accuracy %", justify="right")
    for name, attrs in groups.items():
        def xy(seeds: range, attrs: tuple[str, ...] = attrs) -> tuple[np.ndarray, np.ndarray]:
            xs, ys = [], []
            for s in seeds:
                x, idx = windows(frames[s], attrs, WINDOW, "causal")
                y = labels_at(frames[s], idx)
                keep = np.array([v is not None for v in y])
                xs.append(x[keep].reshape(int(keep.sum()), -1))
                ys.append(y[keep].astype(str))
            return np.concatenate(xs), np.concatenate(ys)

        xtr, ytr = xy(TRAIN_SEEDS)
        xte, yte = xy(TEST_SEEDS)
        rf = RandomForestClassifier(n_estimators=args.trees, n_jobs=1, random_state=0, min_samples_leaf=2)
        rf.fit(xtr, ytr)
        table.add_row(
            name, str(len(attrs)), f"{100 * rf.score(xte, yte):.2f}", f"{100 * rf.score(xtr, ytr):.2f}"
        )
    console.print(table)
    console.print(f"recordings in {cache}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
