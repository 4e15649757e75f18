"""CLI: ``proprio-logs train`` (torch): recordings -> one .onnx model. Thin: parse, call
`proprio_logs.learn.train.train`, save, report."""

from __future__ import annotations

import time
from enum import Enum
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import cli_errors, err, not_annotated, progress_display, warn
from proprio_logs.cli._frames import load_frames, pct
from proprio_logs.cli._options import ForceOpt, JsonOpt, emit_json, wrote

Recs = Annotated[list[Path], typer.Argument(help="Recordings (.mcap, .bag, rosbag2 dir) or fused .parquet frames.")]


class Kind(str, Enum):
    """The model kinds `proprio_logs.learn.metadata.MODEL_KINDS` names."""

    tcn = "tcn"
    tcn_causal = "tcn-causal"
    lstm_ref = "lstm-ref"
    hausdorff_nn = "hausdorff-nn"
    lstm_mixed = "lstm-mixed"
    lstm_per_n = "lstm-per-n"
    gru_prefix = "gru-prefix"


def _attributes(profile: Any, sensors: str | None) -> tuple[str, ...] | None:
    from proprio_logs.errors import ModelError

    if not sensors:
        return None
    groups = profile.attribute_groups()
    chosen: set[str] = set()
    for name in (s.strip() for s in sensors.split(",") if s.strip()):
        if name not in groups:
            raise ModelError(
                f"--sensors: {name!r} is no sensor group of profile {profile.name!r}; expected some of {', '.join(groups)}."
            )
        chosen.update(groups[name])
    return tuple(a for a in profile.attributes if a in chosen)


def _epoch_progress(total: int, label: str) -> tuple[Any, Any]:
    """A progress bar on stderr and the per-epoch callback that advances it."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    progress = progress_display(
        err, TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"), TimeElapsedColumn(), transient=False,
    )
    task = progress.add_task(label, total=total, info="")

    def on_epoch(log: Any) -> None:
        val = f"  val acc {100 * log.val_accuracy:.2f}%" if log.val_accuracy is not None else ""
        progress.update(task, advance=1, info=f"loss {log.loss:.4f}  train acc {100 * log.train_accuracy:.2f}%{val}")

    return progress, on_epoch


def _report_not_annotated(frames: list, prof: Any) -> None:
    from proprio_logs.fusion.labels import other_annotations

    total: dict[str, float] = {}
    for f in frames:
        if "commanded" in f.df.columns:
            for lab, sec in other_annotations(f.df["commanded"].to_list(), prof.classes, 1.0 / f.rate_hz).items():
                total[lab] = total.get(lab, 0.0) + sec
    not_annotated(dict(sorted(total.items(), key=lambda kv: -kv[1])), "not trained on")


def train_cmd(
    recordings: Recs,
    profile: Annotated[str, typer.Option("--profile", "-p", help="Profile name or TOML path.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Model file to write (.onnx).", dir_okay=False)],
    kind: Annotated[Kind, typer.Option("--kind", "-k", help="tcn (centred, offline labelling), tcn-causal (online) or lstm-ref (the reference method's).")] = Kind.tcn,
    sensors: Annotated[str | None, typer.Option(help="Comma-separated sensor groups (joint,imu,current, or IMU parts); default all.")] = None,
    trim: Annotated[float, typer.Option(help="Exclude training steps within this many seconds of a label change (0: keep all).")] = 0.0,
    val: Annotated[list[Path] | None, typer.Option("--val", help="Validation recordings (early stopping); repeatable.")] = None,
    seed: Annotated[int, typer.Option(help="Random seed (reproducible on one machine).")] = 0,
    epochs: Annotated[int | None, typer.Option(help="Epochs (default: the model kind's, 20 for lstm-ref, 30 for tcn).")] = None,
    window: Annotated[int | None, typer.Option("--window", help="Grid steps per input (default: the kind's, 5 for lstm-ref, 31 for tcn; odd for tcn/tcn-causal).")] = None,
    holdout: Annotated[float, typer.Option(help="Without --val: this share of the recordings (at least one of 3 or more, drawn by --seed) is held out for validation and early stopping; 0: train on all, every epoch.")] = 0.15,
    patience: Annotated[int, typer.Option(help="Stop after this many epochs without a validation gain, keeping the best epoch (0: run every epoch).", min=0)] = 6,
    threads: Annotated[int, typer.Option(help="torch compute threads (1 is fastest on a shared 2-core machine: tools/bench/bench_train.py).", min=1)] = 1,
    force: ForceOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Train an activity model on recordings (split by file) and write it as one .onnx file.

    --json prints the model written (kind, window, attributes, epochs, metrics, per-epoch history)."""
    from proprio_logs._io import check_output
    from proprio_logs.learn.metadata import check_window, model_kind
    from proprio_logs.profiles import load_profile

    prof = load_profile(profile)
    from proprio_logs.learn.segments import is_segment_kind, save_segment_model, train_segments

    if is_segment_kind(kind.value):  # whole-segment models (learn.segments): first n readings -> motion
        check_output(output, inputs=list(recordings), force=force)
        seg = train_segments(load_frames(recordings, prof, "fusing"), prof, kind=kind.value, attributes=_attributes(prof, sensors), epochs=epochs, seed=seed)
        save_segment_model(seg, output)
        wrote(output, f": {kind.value} segment model, {len(seg.metadata.classes)} classes, {seg.n_train} segments, {seg.seconds:.1f} s")
        return
    spec = model_kind(kind.value)
    if window is not None:
        check_window(kind.value, window)
    val = list(val or [])
    check_output(output, inputs=[*recordings, *val], force=force)
    attrs = _attributes(prof, sensors)
    frames = load_frames(recordings, prof, "fusing", trim_s=trim if trim > 0 else None)
    val_frames = load_frames(val, prof, "fusing validation") if val else []
    for f in frames + val_frames:
        for w in f.warnings:
            warn(f"{Path(f.source).name}: {w}")
    from proprio_logs.learn.artifact import save_model
    from proprio_logs.learn.train import train

    progress, on_epoch = _epoch_progress(epochs or spec.epochs, f"train {kind.value}")
    with progress:
        res = train(frames, prof, kind=kind.value, attributes=attrs, val_frames=val_frames, seed=seed, epochs=epochs,
                    exclude_near_transition=trim > 0, trim_s=trim if trim > 0 else None, on_epoch=on_epoch, window=window,
                    holdout=0.0 if val else holdout, patience=patience, threads=threads)
    t_save = time.perf_counter()
    save_model(res.model, res.metadata, output, res.stats)
    tr = res.metadata.training
    if tr["val_recordings"] and not val:
        err.print(f"held out for validation: {', '.join(tr['val_recordings'])} (--holdout {holdout:g}; --val to choose)")
    err.print(f"trained: {res.report(epochs or spec.epochs)}, ONNX {time.perf_counter() - t_save:.1f} s")
    if not as_json:
        _report_not_annotated(frames, prof)
    m = res.metadata
    wrote(output, f": {m.kind} ({'causal' if m.causal else 'centred'}, window {m.window}), "
          f"{len(m.attributes)} attributes, {res.n_train} training windows from {len(frames)} recordings, "
          f"{len(res.history)} epochs in {res.seconds:.1f} s"
          + (f", best val acc {pct(m.metrics.get('val_accuracy'))}%" if "val_accuracy" in m.metrics else ""))
    if as_json:
        from dataclasses import asdict

        emit_json({"output": str(output), "kind": m.kind, "causal": m.causal, "window": m.window, "profile": m.profile_name,
                   "attributes": list(m.attributes), "recordings": len(frames), "training_windows": res.n_train,
                   "seconds": res.seconds, "metrics": m.metrics, "history": [asdict(h) for h in res.history],
                   "best_epoch": res.best_epoch, "stopped_early": res.stopped_early, "val_recordings": tr["val_recordings"],
                   "timings": res.timings})


def register(app: typer.Typer) -> None:
    """Add ``train``."""
    app.command("train")(cli_errors(train_cmd))
