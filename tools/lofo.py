#!/usr/bin/env python3
"""Leave one factor out: how far the default TCN carries past the randomised range it saw.

For each randomised factor of `proprio_logs.sim.params.DOMAIN_RANGES` (or a family of them):
simulate Pepper ``script`` recordings with domain randomisation but that factor held at one
extreme (every other factor drawn as ``simulate --randomise`` draws it, a new unit per
recording), train the default kind on them with the shipped recipe (`augment.ROBUST`), and
test on held-out recordings with the factor at the other extreme and at the training extreme;
the shipped ``models/pepper.onnx`` (trained on the whole range) is scored on the same
other-extreme recordings. Writes the rows to ``models/results.json`` (``pepper.lofo``) and
rewrites models/README.md (`train_default_models.write_readme`). Trained models are cached
beside the recordings, so a rerun only re-scores.

    nice -n 10 .venv/bin/python tools/lofo.py [--cache ~/.cache/proprio-logs/sim] [--only lean,noise]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from train_default_models import frames_for, simulate_cached, write_readme  # noqa: E402

FACTORS: dict[str, tuple[dict[str, tuple[float, float]], str, str]] = {
    # name: ({DOMAIN_RANGES key: (training value, test value)}, training label, test label)
    "hip lean and head turn": ({"lean_scale": (1.0, 0.0), "head_turn_scale": (1.0, 0.0)}, "today's (1)", "none (0)"),
    "arm sway": ({"arm_sway": (0.0, 0.15)}, "none", "0.15 rad per m/s^2"),
    "servo gains": ({"servo_gain": (0.6, 1.5)}, "x0.6", "x1.5"),
    "wheel traction": ({"traction_scale": (1.0, 0.3)}, "x1", "x0.3"),
    "IMU mounting": ({"imu_tilt_deg": (0.0, 2.0), "imu_offset": (0.0, 0.1)}, "level, no offset", "2 deg, 0.1 m/s^2"),
    "current sensors": ({"current_gain": (0.8, 1.25), "current_offset": (-0.02, 0.02)}, "x0.8, -2%", "x1.25, +2%"),
    "start latency": ({"latency_scale": (0.5, 2.0)}, "x0.5", "x2"),
    "noise, drop-outs, jitter": ({"noise_scale": (0.5, 2.0), "drop_scale": (0.0, 5.0), "jitter_scale": (0.5, 3.0)},
                                 "x0.5, none, x0.5", "x2, x5, x3"),
}
N_TRAIN, N_TEST = 5, 2
SEED0, UNIT0 = 8000, 100


def recordings(fi: int, name: str, which: str, cache: Path) -> list[Path]:
    """``which`` = train / same / other: the factor at its training value (train, same) or its test
    value (other); seeds and units distinct per factor and set, none of train_default_models'."""
    from proprio_logs.sim.params import Realism, draw_domain

    held, _, _ = FACTORS[name]
    n, k0 = {"train": (N_TRAIN, 0), "same": (N_TEST, N_TRAIN), "other": (N_TEST, N_TRAIN + N_TEST)}[which]
    side = 1 if which == "other" else 0
    ranges = {key: (v[side], v[side]) for key, v in held.items()}
    out = []
    for k in range(k0, k0 + n):
        seed, unit = SEED0 + 100 * fi + k, UNIT0 + 100 * fi + k
        domain = draw_domain("pepper", unit, np.random.default_rng([seed, 0x10F0]), ranges)
        out.append(simulate_cached("pepper", seed, cache, Realism(unit=unit, domain=domain), f"pepper-lofo-{fi}-{which}-{seed}"))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache" / "proprio-logs" / "sim" / "lofo")
    ap.add_argument("--out", type=Path, default=ROOT / "models")
    ap.add_argument("--only", default="", help="comma-separated factor names (default: all)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    from proprio_logs.learn.artifact import save_model
    from proprio_logs.learn.augment import ROBUST
    from proprio_logs.learn.evaluate import evaluate
    from proprio_logs.learn.inference import load_model
    from proprio_logs.learn.train import train

    only = {s.strip() for s in args.only.split(",") if s.strip()}
    shipped = load_model(args.out / "pepper.onnx")
    rows = []
    for fi, (name, (_, train_at, test_at)) in enumerate(FACTORS.items()):
        if only and name not in only:
            continue
        profile, tr = frames_for("pepper", recordings(fi, name, "train", args.cache), args.cache)
        _, same = frames_for("pepper", recordings(fi, name, "same", args.cache), args.cache)
        _, other = frames_for("pepper", recordings(fi, name, "other", args.cache), args.cache)
        mfile = args.cache / f"pepper-lofo-{fi}-s{args.seed}.onnx"
        t0 = time.perf_counter()
        if not mfile.exists():
            res = train(tr, profile, kind="tcn", seed=args.seed, augment=ROBUST)
            save_model(res.model, res.metadata, mfile)
        model = load_model(mfile, profile)
        row = {
            "factor": name, "train_at": train_at, "test_at": test_at, "n_train": len(tr), "n_test": len(other),
            "accuracy_same": evaluate(model, same)[0].all.accuracy, "accuracy_other": evaluate(model, other)[0].all.accuracy,
            "accuracy_shipped": evaluate(shipped, other)[0].all.accuracy,
        }
        rows.append(row)
        print(f"{name:26s} same {100 * row['accuracy_same']:6.2f}  other {100 * row['accuracy_other']:6.2f}  "
              f"shipped {100 * row['accuracy_shipped']:6.2f}  ({time.perf_counter() - t0:.0f} s)", flush=True)
    results_file = args.out / "results.json"
    results = json.loads(results_file.read_text())
    done = {r["factor"] for r in rows}
    kept = [r for r in results.get("pepper", {}).get("lofo", []) if r["factor"] not in done]
    order = list(FACTORS)
    results.setdefault("pepper", {})["lofo"] = sorted(kept + rows, key=lambda r: order.index(r["factor"]))
    results_file.write_text(json.dumps(results, indent=1, sort_keys=True))
    write_readme(results, args.out / "README.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
