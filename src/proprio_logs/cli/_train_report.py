"""What ``train`` prints: the per-epoch bar while it trains, then the model written (or ``--json``)."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from proprio_logs.cli._common import err, not_annotated
from proprio_logs.cli._frames import pct
from proprio_logs.cli._options import emit_json, wrote
from proprio_logs.cli._progress import progress_display


def epoch_progress(total: int, label: str) -> tuple[Any, Any]:
    """A progress bar on stderr and the per-epoch callback that advances it."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    progress = progress_display(
        err,
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        transient=False,
    )
    task = progress.add_task(label, total=total, info="")

    def on_epoch(log: Any) -> None:
        val = f"  val acc {100 * log.val_accuracy:.2f}%" if log.val_accuracy is not None else ""
        progress.update(task, advance=1, info=f"loss {log.loss:.4f}  train acc {100 * log.train_accuracy:.2f}%{val}")

    return progress, on_epoch


def report_trained(
    output: Path,
    res: Any,
    frames: list,
    classes: tuple[str, ...],
    *,
    planned_epochs: int,
    onnx_s: float,
    holdout: float | None,
    as_json: bool,
) -> None:
    """On stderr the held-out recordings (``holdout``: the share drawn, None with --val), timings
    and ``wrote``; the time not annotated on stdout, or the ``--json`` document."""
    from proprio_logs.learn.data import other_annotations_of

    tr = res.metadata.training
    if tr["val_recordings"] and holdout is not None:
        err.print(
            f"held out for validation: {', '.join(tr['val_recordings'])} (--holdout {holdout:g}; --val to choose)"
        )
    err.print(f"trained: {res.report(planned_epochs)}, ONNX {onnx_s:.1f} s")
    if not as_json:
        not_annotated(other_annotations_of(frames, classes), "not trained on")
    m = res.metadata
    wrote(
        output,
        f": {m.kind} ({'causal' if m.causal else 'centred'}, window {m.window}), "
        f"{len(m.attributes)} attributes, {res.n_train} training windows from {len(frames)} recordings, "
        f"{len(res.history)} epochs in {res.seconds:.1f} s"
        + (f", best val acc {pct(m.metrics.get('val_accuracy'))}%" if "val_accuracy" in m.metrics else ""),
    )
    if as_json:
        emit_json(
            {
                "output": str(output),
                "kind": m.kind,
                "causal": m.causal,
                "window": m.window,
                "profile": m.profile_name,
                "attributes": list(m.attributes),
                "recordings": len(frames),
                "training_windows": res.n_train,
                "seconds": res.seconds,
                "metrics": m.metrics,
                "history": [asdict(h) for h in res.history],
                "best_epoch": res.best_epoch,
                "stopped_early": res.stopped_early,
                "val_recordings": tr["val_recordings"],
                "timings": res.timings,
            }
        )
