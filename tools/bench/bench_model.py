#!/usr/bin/env python3
"""Training time and per-window inference latency of each model kind (onnxruntime, one thread).

Trains every kind on synthetic Pepper frames (7 x ~5 min, the method's training-set size) for a
few epochs and reports seconds per epoch and windows per second; then times onnxruntime on one
window at a time (the online `Stepper` case) and on a whole recording in batches.

    .venv/bin/python tools/bench/bench_model.py [--epochs 3] [--kinds lstm-ref,tcn,tcn-causal]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", type=int, default=3)
    ap.add_argument("--kinds", default="lstm-ref,tcn,tcn-causal")
    ap.add_argument("--recordings", type=int, default=7)
    args = ap.parse_args()

    from rich.console import Console
    from rich.table import Table

    from proprio_logs.learn import windows
    from proprio_logs.learn.artifact import to_onnx_bytes
    from proprio_logs.learn.inference import model_from_bytes
    from proprio_logs.learn.synthetic import synthetic_frame
    from proprio_logs.learn.train import train
    from proprio_logs.profiles import load_profile

    profile = load_profile("pepper")
    frames = [synthetic_frame(profile, seed=s, n_steps=3000) for s in range(args.recordings)]
    test = synthetic_frame(profile, seed=99, n_steps=3000)
    table = Table(title=f"pepper, {len(profile.attributes)} attributes, {args.recordings} x 3000 steps, one thread")
    for col in ("model", "params", "train s/epoch", "train windows/s", "ORT µs/window (batch 1)", "Stepper µs/step", "ORT µs/window (recording)"):
        table.add_column(col, justify="right")
    for kind in args.kinds.split(","):
        res = train(frames, profile, kind=kind, epochs=args.epochs, seed=0)
        per_epoch = float(np.median([h.seconds for h in res.history]))
        params = sum(p.numel() for p in res.model.net.parameters())
        m = model_from_bytes(to_onnx_bytes(res.model, res.metadata), kind)
        x, _ = windows.windows(test, m.metadata.attributes, m.metadata.window, m.metadata.mode)
        one = x[:1]
        for _ in range(50):
            m.predict_windows(one)
        n = 2000
        t0 = time.perf_counter()
        for i in range(n):
            m.predict_windows(x[i % len(x)][None])
        single = (time.perf_counter() - t0) / n * 1e6
        step_us = float("nan")
        if m.metadata.causal:
            st = m.stepper()
            rows = test.matrix(m.metadata.attributes)
            t0 = time.perf_counter()
            for r in rows:
                st.push(r, True)
            step_us = (time.perf_counter() - t0) / len(rows) * 1e6
        t0 = time.perf_counter()
        reps = 5
        for _ in range(reps):
            m.predict(test)
        batch = (time.perf_counter() - t0) / reps / len(x) * 1e6
        table.add_row(kind, f"{params:,}", f"{per_epoch:.2f}", f"{res.n_train / per_epoch:,.0f}", f"{single:.1f}",
                      f"{step_us:.1f}", f"{batch:.2f}")
    Console(width=160).print(table)


if __name__ == "__main__":
    main()
