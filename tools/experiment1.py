"""The method's experiment 1: which arm motion is it, after how many readings?

Simulates the data set (`simulate --scenario arm-motions`: 20 motions x 5 per recording; 7
training and 3 test recordings = 35 + 15 samples per motion, 700 / 300, as the method), trains
the five segment classifiers on the joint angles, and prints accuracy after n readings on the
test recordings and, for each of ours, its margin to the best of the method's three at every n;
``--json`` and ``--plot`` write the curves. Recordings already in ``--data``
are reused (same seed, same file). Every figure in models/README.md's experiment-1 table is
one this tool prints.

    .venv/bin/python tools/experiment1.py --data /tmp/exp1 --json exp1.json --plot docs/experiment1.png
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

TRAIN_SEEDS = tuple(range(3000, 3007))
TEST_SEEDS = tuple(range(3007, 3010))
KINDS = ("hausdorff-nn", "lstm-per-n", "lstm-mixed", "gru-prefix", "lda-prefix")
LABELS = {
    "hausdorff-nn": "nearest centroid, Hausdorff (method)",
    "lstm-per-n": "length-dependent LSTM (method)",
    "lstm-mixed": "mixed-length LSTM, zero-padded (method)",
    "gru-prefix": "causal GRU over the prefix (ours)",
    "lda-prefix": "linear discriminant per n, time-aligned (ours)",
}


def simulate_set(data: Path, seeds, *, duration_s: float | None = None) -> list[Path]:
    from proprio_logs.sim import simulate

    data.mkdir(parents=True, exist_ok=True)
    paths = []
    for s in seeds:
        p = data / f"pepper-arm-motions-{s}{'' if duration_s is None else f'-{duration_s:g}s'}.mcap"
        if not p.exists():
            r = simulate("pepper", "arm-motions", s, p, duration_s=duration_s)
            print(f"simulated {p.name}: {r.duration_s:.0f} s in {r.wall_s:.1f} s", flush=True)
        paths.append(p)
    return paths


def run(
    data: Path, *, train_seeds=TRAIN_SEEDS, test_seeds=TEST_SEEDS, kinds=KINDS, readings=(1, 5, 10, 20, 30, 40, 45, 50, 60, 70),
    epochs: int | None = None, duration_s: float | None = None, max_len: int = 70, models: Path | None = None,
) -> dict:
    """Simulate (or reuse), train every kind, evaluate; the result as a JSON-ready dict."""
    from proprio_logs.learn.data import load_frames
    from proprio_logs.learn.early import early_segments
    from proprio_logs.learn.segments import open_segment_model, save_segment_model, train_segments
    from proprio_logs.profiles import load_profile

    prof = load_profile("pepper")
    train_frames = load_frames(simulate_set(data, train_seeds, duration_s=duration_s), prof)
    test_frames = load_frames(simulate_set(data, test_seeds, duration_s=duration_s), prof)
    models = models or data
    models.mkdir(parents=True, exist_ok=True)
    out: dict = {"train_seeds": list(train_seeds), "test_seeds": list(test_seeds), "models": {}}
    for kind in kinds:
        t0 = time.perf_counter()
        res = train_segments(train_frames, prof, kind=kind, epochs=epochs, max_len=max_len)
        path = save_segment_model(res, models / f"experiment1-{kind}.onnx")
        curve = early_segments(open_segment_model(path), test_frames)
        d = curve.to_dict()
        d.update(label=LABELS[kind], n_train=res.n_train, train_s=round(time.perf_counter() - t0, 1),
                 first_100=curve.first_reaching(1.0), first_99=curve.first_reaching(0.99))
        out["models"][kind] = d
        print(f"{kind}: {res.n_train} training segments, {d['train_s']} s, 100% from reading {d['first_100']}", flush=True)
    out["n_test"] = next(iter(out["models"].values()))["count"][0] if out["models"] else 0
    out["table_readings"] = [n for n in readings if n <= max_len]
    return out


def table(result: dict) -> str:
    ns = result["table_readings"]
    lines = ["| model | " + " | ".join(f"n={n}" for n in ns) + " | 100% from n |",
             "| --- | " + " | ".join("---:" for _ in ns) + " | ---: |"]
    for d in result["models"].values():
        acc = {r: a for r, a in zip(d["readings"], d["accuracy"])}
        lines.append(f"| {d['label']} | " + " | ".join(f"{100 * acc[n]:.1f}" for n in ns) + f" | {d['first_100'] or '-'} |")
    return "\n".join(lines)


METHOD = ("hausdorff-nn", "lstm-per-n", "lstm-mixed")


def margins(result: dict) -> list[str]:
    """Per model of ours: its accuracy less the best of the method's models at each n, the worst
    of them and every n where it is behind."""
    method = [result["models"][k]["accuracy"] for k in METHOD if k in result["models"]]
    if not method:
        return []
    best = [max(a) for a in zip(*method)]
    lines = []
    for k, d in result["models"].items():
        if k in METHOD:
            continue
        diff = [a - b for a, b in zip(d["accuracy"], best)]
        worst = min(range(len(diff)), key=lambda i: diff[i])
        behind = [f"n={d['readings'][i]} ({100 * d['accuracy'][i]:.1f} < {100 * best[i]:.1f})" for i in range(len(diff)) if diff[i] < -1e-12]
        lines.append(f"{k} less the method's best: worst {100 * diff[worst]:+.1f} points at n={d['readings'][worst]}; "
                     + (f"behind at {', '.join(behind)}" if behind else "at least as accurate at every n"))
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=Path("/tmp/proprio-experiment1"), help="Folder of the simulated recordings and models.")
    ap.add_argument("--readings", default="1,5,10,20,30,40,45,50,60,70", help="Readings shown in the table.")
    ap.add_argument("--json", type=Path, help="Write the curves (per model: accuracy at every n) here.")
    ap.add_argument("--plot", type=Path, help="Write a PNG of the curves here.")
    ap.add_argument("--epochs", type=int, help="Epochs per network (default: each kind's).")
    ap.add_argument("--train-seeds", default=",".join(map(str, TRAIN_SEEDS)))
    ap.add_argument("--test-seeds", default=",".join(map(str, TEST_SEEDS)))
    ap.add_argument("--duration", type=float, help="Simulate only this many seconds per recording (quick runs).")
    ap.add_argument("--max-len", type=int, default=70, help="Longest prefix (readings).")
    ap.add_argument("--kinds", default=",".join(KINDS))
    a = ap.parse_args()
    seeds = lambda s: tuple(int(x) for x in s.split(",") if x)  # noqa: E731
    res = run(a.data, train_seeds=seeds(a.train_seeds), test_seeds=seeds(a.test_seeds), kinds=tuple(a.kinds.split(",")),
              readings=seeds(a.readings), epochs=a.epochs, duration_s=a.duration, max_len=a.max_len)
    n_train = next(iter(res["models"].values()))["n_train"] if res["models"] else 0
    print(f"\nAccuracy % after n readings: {n_train} training segments ({len(res['train_seeds'])} recordings), "
          f"{res['n_test']} test segments ({len(res['test_seeds'])} held-out recordings)\n")
    print(table(res))
    if res["models"]:
        classes = len(next(iter(res["models"].values()))["classes"])
        print(f"\nchance: {100 / classes:.1f}% (1 of {classes} classes); one test segment is {100 / max(res['n_test'], 1):.2f} points")
    print("\n" + "\n".join(margins(res)))
    if a.json:
        a.json.write_text(json.dumps(res, indent=1))
    if a.plot:
        from proprio_logs.learn.early import EarlyCurve, plot_early

        curves = [EarlyCurve(d["label"], k, True, d["readings"], d["accuracy"], d["count"], d["classes"]) for k, d in res["models"].items()]
        plot_early(curves, a.plot, title=f"Experiment 1 (simulated Pepper, 20 arm motions): {res['n_test']} held-out segments")
        print(f"wrote {a.plot}")


if __name__ == "__main__":
    main()
