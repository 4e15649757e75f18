"""Real data sets, our whole path unedited: `profile init` on the training runs, `train`, `evaluate`.

For each data set converted by ``tools/datasets/<name>.py`` into ``DATA/<name>/mcap/`` (with its
``splits.json``): drafts the profile from the training recordings (``proprio-logs profile init``,
not edited), trains the default kind on them, evaluates on the test recordings and prints, per
data set, accuracy and macro-F1 (over the classes present in the test runs) beside the published
method's figure on the published split. The published splits cut runs in time (terrain sets) or
none is published (UR3 CobotOps, HIRO phases): the rows say which. Running the published methods
themselves on our split is not done here yet. Outputs (profile, model, evaluation JSON, a
summary JSON) go to ``--out``. Usage:

    nice -n 10 .venv/bin/python tools/bench/real_data.py [--data /work/data] [--out /tmp/real_data]
        [--only vulpi,hiro_snap] [--kind tcn] [--json results.json]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

DATASETS = ("borealtc", "vulpi", "ur3_cobotops", "hiro_snap", "hapt")
PUBLISHED: dict[str, dict[str, object]] = {
    "borealtc": {
        "method": "CNN on 1.7 s spectrograms (LaRocque et al. 2024)",
        "accuracy": 0.9396,
        "macro_f1": 0.9399,
        "split": "5-fold over 5 s partitions of every run (time inside runs)",
    },
    "vulpi": {
        "method": "CNN on 1.7 s spectrograms (Vulpi et al. 2021, BorealTC's run)",
        "accuracy": 0.9412,
        "macro_f1": 0.9417,
        "split": "5-fold over 5 s partitions of every run (time inside runs)",
    },
    "ur3_cobotops": {"method": "none published", "accuracy": None, "macro_f1": None, "split": "none"},
    "hiro_snap": {
        "method": "none published for phases (RCBHT verifies whole trials)",
        "accuracy": None,
        "macro_f1": None,
        "split": "none",
    },
    "hapt": {
        "method": "TAHAR, SVM on 561 features (Reyes-Ortiz et al. 2016)",
        "accuracy": None,
        "macro_f1": None,
        "split": "the same 21/9 volunteers",
    },
}


def cli() -> str:
    """The proprio-logs command of the interpreter running this script."""
    exe = Path(sys.executable).with_name("proprio-logs")
    return str(exe) if exe.exists() else shutil.which("proprio-logs") or "proprio-logs"


def run(args: list[str], log: Path) -> subprocess.CompletedProcess:
    """Run one proprio-logs command; its stderr goes to ``log``; exit on failure with its tail."""
    proc = subprocess.run([cli(), *args], capture_output=True, text=True)
    log.write_text(proc.stderr, encoding="utf-8")
    if proc.returncode != 0:
        tail = "\n".join(proc.stderr.strip().splitlines()[-5:])
        raise RuntimeError(f"proprio-logs {args[0]} failed (exit {proc.returncode}):\n{tail}")
    return proc


def bench(name: str, data: Path, out: Path, kind: str) -> dict[str, object]:
    """Draft, train and evaluate one data set; its row of the results."""
    folder = data / name / "mcap"
    splits = json.loads((folder / "splits.json").read_text(encoding="utf-8"))
    train = [str(folder / f) for f in splits["train"]]
    test = [str(folder / f) for f in splits["test"]]
    work = out / name
    work.mkdir(parents=True, exist_ok=True)
    profile, model = work / "profile.toml", work / "model.onnx"
    t0 = time.perf_counter()
    run(["profile", "init", *train, "-o", str(profile), "--force"], work / "profile_init.log")
    t1 = time.perf_counter()
    run(["train", *train, "--profile", str(profile), "--kind", kind, "-o", str(model), "--force"], work / "train.log")
    t2 = time.perf_counter()
    proc = run(["evaluate", str(model), *test, "--json"], work / "evaluate.log")
    (work / "evaluate.json").write_text(proc.stdout, encoding="utf-8")
    ev = json.loads(proc.stdout)["evaluation"]
    return {
        "dataset": name,
        "train_runs": len(train),
        "test_runs": len(test),
        "classes": ev["classes"],
        "absent_in_test": ev["all"].get("absent", []),
        "steps": ev["all"]["n"],
        "accuracy": ev["all"]["accuracy"],
        "macro_f1": ev["all"]["macro_f1"],
        "accuracy_core": ev["core"]["accuracy"],
        "macro_f1_core": ev["core"]["macro_f1"],
        "seconds": {"profile_init": t1 - t0, "train": t2 - t1, "evaluate": time.perf_counter() - t2},
        "published": PUBLISHED[name],
    }


def pct(x: object) -> str:
    return "-" if x is None else f"{100 * float(x):.1f}"  # type: ignore[arg-type]


def table(rows: list[dict[str, object]]) -> str:
    lines = [
        "| data set | runs train/test | ours acc % | ours macro-F1 % | published method | its acc % | its macro-F1 % | its split |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["published"]
        assert isinstance(p, dict)
        lines.append(
            f"| {r['dataset']} | {r['train_runs']}/{r['test_runs']} | {pct(r['accuracy'])} | {pct(r['macro_f1'])} "
            f"| {p['method']} | {pct(p['accuracy'])} | {pct(p['macro_f1'])} | {p['split']} |"
        )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--data", type=Path, default=Path("/work/data"), help="folder holding <name>/mcap/")
    ap.add_argument("--out", type=Path, default=Path("/tmp/real_data"), help="profiles, models, evaluations")
    ap.add_argument("--only", default=",".join(DATASETS), help="comma-separated data sets")
    ap.add_argument("--kind", default="tcn", help="train --kind")
    ap.add_argument("--json", type=Path, help="write the rows here too")
    args = ap.parse_args()
    rows = []
    for name in [n for n in args.only.split(",") if n]:
        if name not in PUBLISHED:
            print(f"error: unknown data set {name!r}; expected some of {', '.join(DATASETS)}.", file=sys.stderr)
            return 2
        if not (args.data / name / "mcap" / "splits.json").is_file():
            print(
                f"skipped {name}: no {args.data / name / 'mcap' / 'splits.json'} (run tools/datasets/{name}.py)",
                file=sys.stderr,
            )
            continue
        try:
            rows.append(bench(name, args.data, args.out, args.kind))
        except RuntimeError as exc:
            print(f"{name}: {exc}", file=sys.stderr)
            continue
        r = rows[-1]
        print(
            f"{name}: accuracy {pct(r['accuracy'])} %, macro-F1 {pct(r['macro_f1'])} % "
            f"({r['steps']} test steps; {r['seconds']})",
            file=sys.stderr,
        )
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
