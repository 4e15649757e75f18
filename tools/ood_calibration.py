#!/usr/bin/env python3
"""The out-of-distribution warning of the shipped Pepper default, in and out of its training range.

Scores (`learn.ood`: per attribute and, when the model has them, its penultimate features) the
held-out recordings of ``tools/train_default_models.py`` (today's corner and randomised: in
distribution, must not warn) and ``script`` recordings with one randomised factor beyond the range
the model was trained on (`DOMAIN_RANGES`; every other factor randomised): should warn; also
`score_diff_control.py`'s 20 clean recordings (in distribution). Prints one
row per recording (share of windows out by attributes and by features, warned, the model's
accuracy there) and the warn rates.

    nice -n 10 .venv/bin/python tools/ood_calibration.py [--model models/pepper.onnx] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from train_default_models import N_TRAIN, frames_for, simulate_all, simulate_cached  # noqa: E402

BEYOND: dict[str, dict[str, tuple[float, float]]] = {
    # factor beyond its randomised range (DOMAIN_RANGES), the rest drawn as --randomise does
    "hip lean x2": {"lean_scale": (2.0, 2.0), "head_turn_scale": (2.0, 2.0)},
    "arm sway 0.4 rad per m/s^2": {"arm_sway": (0.4, 0.4)},
    "servo gains x0.3": {"servo_gain": (0.3, 0.3)},
    "wheel traction x0.1": {"traction_scale": (0.1, 0.1)},
    "IMU tilted 8 deg": {"imu_tilt_deg": (8.0, 8.0)},
    "current gain x2": {"current_gain": (2.0, 2.0)},
    "start latency x4": {"latency_scale": (4.0, 4.0)},
    "noise x5": {"noise_scale": (5.0, 5.0)},
}
N_PER, SEED0, UNIT0 = 2, 9000, 900


def beyond_recordings(cache: Path) -> dict[str, list[Path]]:
    from proprio_logs.sim.params import Realism, draw_domain

    out = {}
    for fi, (name, ranges) in enumerate(BEYOND.items()):
        out[name] = []
        for k in range(N_PER):
            seed, unit = SEED0 + 10 * fi + k, UNIT0 + 10 * fi + k
            domain = draw_domain("pepper", unit, np.random.default_rng([seed, 0x00D]), ranges)
            out[name].append(simulate_cached("pepper", seed, cache, Realism(unit=unit, domain=domain), f"pepper-beyond-{fi}-{seed}"))
    return out


def clean_recordings(cache: Path) -> list[Path]:
    """`tools/score_diff_control.py`'s clean ``script`` recordings, today's corner and randomised."""
    from score_diff_control import CLEAN_SEEDS

    from proprio_logs.sim.params import Realism

    return [
        simulate_cached("pepper", seed, cache, Realism(randomise=True, unit=seed % 7 + 1) if rnd else Realism(),
                        f"pepper-clean-{seed}{'-rnd' if rnd else ''}")
        for rnd in (False, True) for seed in CLEAN_SEEDS
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=ROOT / "models" / "pepper.onnx")
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache" / "proprio-logs" / "sim")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    from proprio_logs.learn.evaluate import evaluate
    from proprio_logs.learn.inference import load_model

    model = load_model(args.model)
    profile, corner = frames_for("pepper", simulate_all("pepper", args.cache), args.cache)
    _, rand = frames_for("pepper", simulate_all("pepper", args.cache, randomised=True), args.cache)
    groups = {"in distribution: today's corner": corner[N_TRAIN:], "in distribution: randomised": rand[N_TRAIN:]}
    clean = clean_recordings(args.cache / "clean")
    groups["in distribution: clean, score_diff_control's"] = frames_for("pepper", clean, args.cache / "clean")[1]
    for name, paths in beyond_recordings(args.cache / "beyond").items():
        groups[f"beyond: {name}"] = frames_for("pepper", paths, args.cache / "beyond")[1]
    rows = []
    print(f"{'recordings':44s} {'recording':34s} {'attributes %':>12s} {'features %':>10s}  warns  accuracy %")
    for gname, frames in groups.items():
        for f in frames:
            s = model.ood(f)
            feat = s.features.share if s.features is not None else float("nan")
            acc = evaluate(model, [f])[0].all.accuracy
            rows.append({"group": gname, "recording": Path(f.source).name, "attributes": s.share, "features": feat,
                         "warned": s.flagged, "accuracy": acc})
            print(f"{gname:44s} {Path(f.source).name:34s} {100 * s.share:12.1f} {100 * feat:10.1f}  "
                  f"{'yes' if s.flagged else 'no ':5s} {100 * acc:10.2f}")
    ind = [r for r in rows if r["group"].startswith("in distribution")]
    out = [r for r in rows if r["group"].startswith("beyond")]
    print(f"warn rate in distribution: {sum(r['warned'] for r in ind)}/{len(ind)}; "
          f"beyond the training range: {sum(r['warned'] for r in out)}/{len(out)} "
          f"(features alone: {sum(r['features'] > model.stats.penultimate.warn_share for r in out)}/{len(out)}, "  # type: ignore[union-attr]
          f"attributes alone: {sum(r['attributes'] > model.stats.warn_share for r in out)}/{len(out)})")  # type: ignore[union-attr]
    pen = model.stats.penultimate  # type: ignore[union-attr]
    if pen is not None:
        print(f"largest feature share in distribution: {100 * max(r['features'] for r in ind):.1f}% of {len(ind)} recordings; "
              f"the features warn above {100 * pen.warn_share:.0f}%")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
