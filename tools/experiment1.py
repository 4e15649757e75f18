"""The method's experiment 1: which arm motion is it, after how many readings?

Simulates the data set (`simulate --scenario arm-motions`: 20 motions x 5 per recording; 7
training and 3 test recordings = 35 + 15 samples per motion, 700 / 300, as the method), trains
the five segment classifiers on the joint angles, and prints accuracy after n readings on the
test recordings and, for each of ours, its margin to the best of the method's three at every n
(where behind, with an exact McNemar test on the segments the two disagree on), and per model
the readings at which it is not above chance (one-sided exact binomial test) with 95%
Clopper-Pearson intervals; ``--json`` and ``--plot`` write the curves. Recordings already in
``--data`` are reused (same seed, same file); ``--reuse`` also reuses models saved there by an
earlier run on the same training recordings. Every figure in models/README.md's experiment-1
table is one this tool prints.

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


def segment_hits(model, frames, max_len: int) -> list[str]:
    """Per n = 1 .. ``max_len``: '1' / '0' per test segment of at least n readings (in
    `early_segments`' order), right or wrong after its first n."""
    import numpy as np

    from proprio_logs.learn.segments import segment_sequences

    m = model.metadata
    seqs, labs = segment_sequences(frames, m.attributes, max_len=max_len, exclude=())
    keep = [i for i, c in enumerate(labs) if c in m.classes]
    y = np.array([m.classes.index(labs[i]) for i in keep])
    lens = np.array([len(seqs[i]) for i in keep])
    out = []
    for n in range(1, max_len + 1):
        idx = np.flatnonzero(lens >= n)
        p = model.predict_prefix([seqs[keep[i]] for i in idx], n) if len(idx) else np.zeros((0, 1))
        out.append("".join("1" if h else "0" for h in p.argmax(axis=1) == y[idx]))
    return out


def reusable(path: Path, train_paths, max_len: int, epochs: int | None):
    """The segment model saved at ``path`` if it was trained on exactly ``train_paths`` with prefixes
    up to ``max_len`` (and ``epochs``, if given)."""
    from proprio_logs.learn.segments import open_segment_model

    if not path.exists():
        return None
    m = open_segment_model(path)
    t = m.metadata.training
    same = t.get("recordings") == [p.name for p in train_paths] and m.metadata.window == max_len
    return m if same and (epochs is None or t.get("epochs") == epochs) else None


def run(
    data: Path, *, train_seeds=TRAIN_SEEDS, test_seeds=TEST_SEEDS, kinds=KINDS, readings=(1, 5, 10, 20, 30, 40, 45, 50, 60, 70),
    epochs: int | None = None, duration_s: float | None = None, max_len: int = 70, models: Path | None = None,
    reuse: tuple[str, ...] = (),
) -> dict:
    """Simulate (or reuse), train every kind (or reuse those of ``reuse`` saved by an earlier run), evaluate;
    the result as a JSON-ready dict."""
    from proprio_logs.api import load_frames
    from proprio_logs.learn.early import early_segments
    from proprio_logs.learn.segments import open_segment_model, save_segment_model, train_segments
    from proprio_logs.profiles import load_profile

    prof = load_profile("pepper")
    train_paths = simulate_set(data, train_seeds, duration_s=duration_s)
    train_frames = load_frames(train_paths, prof)
    test_frames = load_frames(simulate_set(data, test_seeds, duration_s=duration_s), prof)
    models = models or data
    models.mkdir(parents=True, exist_ok=True)
    out: dict = {"train_seeds": list(train_seeds), "test_seeds": list(test_seeds), "models": {}}
    for kind in kinds:
        t0 = time.perf_counter()
        path = models / f"experiment1-{kind}.onnx"
        model = reusable(path, train_paths, max_len, epochs) if kind in reuse else None
        reused = model is not None
        if model is None:
            res = train_segments(train_frames, prof, kind=kind, epochs=epochs, max_len=max_len)
            model = open_segment_model(save_segment_model(res, path))
        curve = early_segments(model, test_frames)
        d = curve.to_dict()
        wall = model.metadata.training["seconds"] if reused else time.perf_counter() - t0  # reused: its training alone
        d.update(label=LABELS[kind], n_train=model.metadata.training["n_segments"], train_s=round(wall, 1),
                 first_100=curve.first_reaching(1.0), first_99=curve.first_reaching(0.99),
                 hits=segment_hits(model, test_frames, max_len), reused=reused)
        if "lda" in model.metadata.training:
            d["lda"] = model.metadata.training["lda"]
        out["models"][kind] = d
        how = f"reused {path.name}" if d["reused"] else f"{d['train_s']} s"
        print(f"{kind}: {d['n_train']} training segments, {how}, 100% from reading {d['first_100']}", flush=True)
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


def _ranges(ns: list[int]) -> str:
    """1, 2, 3, 5 -> '1-3, 5'."""
    out: list[str] = []
    for n in ns:
        if out and int(out[-1].split("-")[-1]) == n - 1:
            out[-1] = f"{out[-1].split('-')[0]}-{n}"
        else:
            out.append(str(n))
    return ", ".join(out)


def mcnemar_p(ours: str, other: str) -> float:
    """Exact two-sided McNemar test of two models' hits on the same segments ('1' right, '0' wrong)."""
    from scipy.stats import binomtest

    b = sum(a == "1" and o == "0" for a, o in zip(ours, other))
    c = sum(a == "0" and o == "1" for a, o in zip(ours, other))
    return float(binomtest(b, b + c, 0.5).pvalue) if b + c else 1.0


def margins(result: dict) -> list[str]:
    """Per model of ours: its accuracy less the best of the method's models at each n, the worst
    of them and every n where it is behind, with the exact McNemar p against that best model if
    the result has each segment's hits (more than 6 such n: their ranges and those of p < 0.05)."""
    method = [k for k in METHOD if k in result["models"]]
    if not method:
        return []
    accs = [result["models"][k]["accuracy"] for k in method]
    best = [max(a) for a in zip(*accs)]
    best_kind = [method[max(range(len(method)), key=lambda j: (a[j], -j))] for a in zip(*accs)]
    lines = []
    for k, d in result["models"].items():
        if k in METHOD:
            continue
        diff = [a - b for a, b in zip(d["accuracy"], best)]
        worst = min(range(len(diff)), key=lambda i: diff[i])
        behind, tests, low = [], [], []
        for i in (i for i in range(len(diff)) if diff[i] < -1e-12):
            n, hits = d["readings"][i], (d.get("hits"), result["models"][best_kind[i]].get("hits"))
            p = mcnemar_p(hits[0][i], hits[1][i]) if all(hits) else None
            tests.append(f", {best_kind[i]}, McNemar p={p:.2f}" if p is not None else "")
            behind.append((i, n))
            if p is not None and p < 0.05:
                low.append(n)
        if len(behind) <= 6:
            where = ", ".join(f"n={n} ({100 * d['accuracy'][i]:.1f} < {100 * best[i]:.1f}{t})" for (i, n), t in zip(behind, tests))
        else:
            where = f"{len(behind)} n: {_ranges([n for _, n in behind])}; McNemar p < 0.05 at {_ranges(low) if low else 'none'}"
        lines.append(f"{k} less the method's best: worst {100 * diff[worst]:+.1f} points at n={d['readings'][worst]}; "
                     + (f"behind at {where}" if behind else "at least as accurate at every n"))
    return lines


def chance(result: dict, readings=(1, 2), alpha: float = 0.05) -> list[str]:
    """Per model: the n at which its accuracy is not above chance (one-sided exact binomial test at
    ``alpha`` against 1 / classes) and its hits with 95% Clopper-Pearson intervals at ``readings``."""
    from scipy.stats import binomtest

    lines = []
    for k, d in result["models"].items():
        p0 = 1.0 / len(d["classes"])
        hits = [round(a * c) for a, c in zip(d["accuracy"], d["count"])]
        tests = [binomtest(h, c, p0, alternative="greater") for h, c in zip(hits, d["count"])]
        at = [n for n, t in zip(d["readings"], tests) if t.pvalue >= alpha]
        cis = []
        for n in (n for n in readings if n in d["readings"]):
            i = d["readings"].index(n)
            ci = binomtest(hits[i], d["count"][i]).proportion_ci(0.95, method="exact")
            cis.append(f"n={n} {hits[i]}/{d['count'][i]} ({100 * ci.low:.1f}-{100 * ci.high:.1f}%, p={tests[i].pvalue:.2f})")
        lines.append(f"{k}: not above chance at n={_ranges(at) if at else 'none'}; " + ", ".join(cis))
    return lines


def shrinkage_lines(result: dict, readings=(1, 2)) -> list[str]:
    """Per model with a cross-validated shrinkage per n (lda-prefix): the runs of n sharing one and
    the cross-validated accuracy at ``readings``."""
    lines = []
    for k, d in result["models"].items():
        if not d.get("lda"):
            continue
        sh, acc = d["lda"]["shrinkage"], d["lda"]["cv_accuracy"]
        runs: list[list] = []
        for n, v in enumerate(sh, 1):
            if runs and runs[-1][2] == v:
                runs[-1][1] = n
            else:
                runs.append([n, n, v])
        text = ", ".join(f"n={a}{f'-{b}' if b > a else ''} {v:g}" for a, b, v in runs)
        cv = ", ".join(f"n={n} {100 * acc[n - 1]:.1f}%" for n in readings if n <= len(acc))
        lines.append(f"{k} shrinkage by n ({d['lda']['folds']} folds by {d['lda'].get('folds_by', 'recording')} of the training set, "
                     f"mean over n +- {d['lda']['window']}): {text}; cross-validated accuracy at {cv}")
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
    ap.add_argument("--reuse", default="", help="Kinds whose model saved in --data by an earlier run on the same training "
                    "recordings is reused instead of trained (e.g. lstm-per-n,lstm-mixed,gru-prefix).")
    ap.add_argument("--ci-readings", default="1,2", help="Readings at which the chance lines give each model's 95%% interval.")
    a = ap.parse_args()
    seeds = lambda s: tuple(int(x) for x in s.split(",") if x)  # noqa: E731
    res = run(a.data, train_seeds=seeds(a.train_seeds), test_seeds=seeds(a.test_seeds), kinds=tuple(a.kinds.split(",")),
              readings=seeds(a.readings), epochs=a.epochs, duration_s=a.duration, max_len=a.max_len,
              reuse=tuple(k for k in a.reuse.split(",") if k))
    n_train = next(iter(res["models"].values()))["n_train"] if res["models"] else 0
    print(f"\nAccuracy % after n readings: {n_train} training segments ({len(res['train_seeds'])} recordings), "
          f"{res['n_test']} test segments ({len(res['test_seeds'])} held-out recordings)\n")
    print(table(res))
    if res["models"]:
        classes = len(next(iter(res["models"].values()))["classes"])
        print(f"\nchance: {100 / classes:.1f}% (1 of {classes} classes); one test segment is {100 / max(res['n_test'], 1):.2f} points")
    print("\n" + "\n".join(margins(res)))
    if shrinkage_lines(res):
        print("\n" + "\n".join(shrinkage_lines(res, seeds(a.ci_readings))))
    print("\nAgainst chance (one-sided exact binomial test, p >= 0.05 is not above; 95% Clopper-Pearson intervals):\n"
          + "\n".join(chance(res, seeds(a.ci_readings))))
    if a.json:
        a.json.write_text(json.dumps(res, indent=1))
    if a.plot:
        from proprio_logs.learn.early import EarlyCurve, plot_early

        curves = [EarlyCurve(d["label"], k, True, d["readings"], d["accuracy"], d["count"], d["classes"]) for k, d in res["models"].items()]
        plot_early(curves, a.plot, title=f"Experiment 1 (simulated Pepper, 20 arm motions): {res['n_test']} held-out segments")
        print(f"wrote {a.plot}")


if __name__ == "__main__":
    main()
