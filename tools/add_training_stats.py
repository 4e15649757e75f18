#!/usr/bin/env python3
"""Add training statistics (`proprio_logs.learn.ood`) to the shipped models without retraining.

Regenerates the training recordings ``tools/train_default_models.py`` used (same seeds, unit 0,
the first 7 of each robot), checks that they are the ones the model was trained on (the scaler
folded into the graph must equal their mean and standard deviation), computes the statistics and
rewrites only the ``proprio_logs.training_stats`` metadata property of each ``models/*.onnx``:
the graph and its weights stay byte-identical (checked). Prints, per model, the share of
windows out of distribution on the held-out recordings. Models that ``tools/train_default_models.py``
writes now carry their statistics (with the penultimate features') from training; this is for
files trained before (a model trained on other recordings is refused, naming them).

    .venv/bin/python tools/add_training_stats.py [--robots pepper,nao] [--cache ~/.cache/proprio-logs/sim]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from train_default_models import N_TRAIN, VARIANTS, frames_for, simulate_all  # noqa: E402


def folded_scaler(proto, d: int) -> tuple[np.ndarray, np.ndarray]:
    """The (mean, scale) initialisers ``models.Exported`` folds into the graph."""
    from onnx import numpy_helper

    inits = {i.name: numpy_helper.to_array(i) for i in proto.graph.initializer}
    return inits["mean"].reshape(d), inits["scale"].reshape(d)


def with_stats(path: Path, frames, profile, held_out) -> str:
    import onnx

    from proprio_logs._io import atomic_path
    from proprio_logs.learn.inference import model_from_bytes
    from proprio_logs.learn.metadata import METADATA_KEY, ModelMetadata
    from proprio_logs.learn.ood import STATS_KEY, TrainingStats, sensor_map

    blob = path.read_bytes()
    proto = onnx.load_from_string(blob)
    props = {p.key: p.value for p in proto.metadata_props}
    meta = ModelMetadata.from_json(props[METADATA_KEY], source=path.name)
    names = [Path(f.source).name for f in frames]
    if list(meta.training.get("recordings", [])) != names:
        raise SystemExit(f"{path.name} was trained on {meta.training.get('recordings')}, not {names}")
    stats = TrainingStats.fit(frames, meta.attributes, window=meta.window, mode=meta.mode, sensors=sensor_map(profile))
    mean, scale = folded_scaler(proto, len(meta.attributes))
    if np.abs(mean - stats.mean.astype(np.float32)).max() > 1e-5 or np.abs(scale - stats.std.astype(np.float32)).max() > 1e-5:
        raise SystemExit(f"{path.name}: the regenerated training recordings are not the ones it was trained on (scaler differs)")
    graph = proto.graph.SerializeToString()
    for p in [p for p in proto.metadata_props if p.key == STATS_KEY]:
        proto.metadata_props.remove(p)
    entry = proto.metadata_props.add()
    entry.key, entry.value = STATS_KEY, stats.to_json()
    new = proto.SerializeToString()
    assert onnx.load_from_string(new).graph.SerializeToString() == graph  # weights untouched
    with atomic_path(path) as tmp:
        tmp.write_bytes(new)
        tmp.chmod(0o644)
    m = model_from_bytes(new, path.name)
    shares = [m.ood(f).share for f in held_out]
    return (f"{path.name}: {stats.n_rows} training rows, window {stats.window} {stats.mode}; training windows p99.9 "
            f"{stats.calibration.get('p999', 0):.3f} (threshold {stats.threshold}); held out out-of-distribution "
            + ", ".join(f"{100 * s:.2f}%" for s in shares))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="pepper,nao")
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache" / "proprio-logs" / "sim")
    ap.add_argument("--models", type=Path, default=ROOT / "models")
    args = ap.parse_args()
    for robot in [r.strip() for r in args.robots.split(",") if r.strip()]:
        profile, frames = frames_for(robot, simulate_all(robot, args.cache), args.cache)
        for _, fname in VARIANTS:
            path = args.models / fname.format(r=robot)
            if path.exists():
                print(with_stats(path, frames[:N_TRAIN], profile, frames[N_TRAIN:]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
