"""CLI: ``proprio-logs evaluate`` (onnxruntime; ``--ablation`` trains with torch). Thin: parse,
call `proprio_logs.learn.evaluate`, print the tables (or ``--json``)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, out, warn
from proprio_logs.cli._evaluate_options import (
    AblationOpt,
    CompareOpt,
    EarlyOpt,
    EpochsOpt,
    EvalForceOpt,
    EvalJsonOpt,
    EvalOutputOpt,
    EvalProfileOpt,
    EvalRecordingsArg,
    ModelArg,
    PlotsOpt,
    PredictionsOpt,
    SeedOpt,
    TrainRecsOpt,
)
from proprio_logs.cli._evaluate_tables import print_report
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, evaluate_many
from proprio_logs.cli._frames import load_frames, pct
from proprio_logs.cli._options import emit_json
from proprio_logs.cli._progress import progress_display


def evaluate_cmd(
    model: ModelArg,
    recordings: EvalRecordingsArg = None,
    as_json: EvalJsonOpt = False,
    plots: PlotsOpt = None,
    predictions: PredictionsOpt = None,
    ablation: AblationOpt = False,
    train_recs: TrainRecsOpt = None,
    seed: SeedOpt = 0,
    epochs: EpochsOpt = None,
    profile: EvalProfileOpt = None,
    out_arg: EvalOutputOpt = None,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    force: EvalForceOpt = False,
    early: EarlyOpt = False,
    compare: CompareOpt = None,
) -> None:
    """Accuracy, per-class accuracy, macro-F1 and confusion of a model, with and without near-transition
    steps; per recording and pooled. Recordings run on --workers processes or --ray (not with --ablation or
    --compare). --compare scores other models beside it on the steps every one of them covers."""
    from proprio_logs.errors import ModelError
    from proprio_logs.learn.data import near_transition
    from proprio_logs.learn.evaluate import evaluate, plot_confusion, predictions_table
    from proprio_logs.learn.inference import open_model

    if early:
        from proprio_logs.api import evaluate_early
        from proprio_logs.fleet import expand_inputs
        from proprio_logs.learn.early import early_table, plot_early

        curve = evaluate_early(model, expand_inputs(recordings or [], from_list=from_list), profile=profile)
        if plots is not None:
            plots.mkdir(parents=True, exist_ok=True)
            plot_early([curve], plots / f"{model.stem}-early.png", title=f"{model.stem}: accuracy after n readings")
        if as_json:
            emit_json({"model": str(model), "early": curve.to_dict()})
        else:
            out.print(early_table(curve), highlight=False)
        return
    m = open_model(model, profile)
    prof = m.profile
    for w in m.warnings:
        warn(w)
    if ablation and not train_recs:
        raise ModelError("--ablation needs training recordings: pass them with --train REC (repeatable).")
    if compare and (out_arg or workers or ray):
        raise ModelError("--compare runs in this process: drop -o, --workers and --ray.", param="compare")
    others = [open_model(c, prof) for c in compare or []]
    for d in (plots, predictions):
        if d is not None:
            d.mkdir(parents=True, exist_ok=True)
    from proprio_logs.fleet import expand_inputs

    paths = expand_inputs(recordings or [], from_list=from_list)
    failed, frames = 0, []
    if ablation or others:  # the study retrains, the comparison predicts again: frames stay in this process
        frames = load_frames(paths, prof, "fusing")
        ev, preds = evaluate(m, frames)
        tables = {
            Path(f.source).stem or "recording": predictions_table(p, near_transition(f)) for f, p in zip(frames, preds)
        }
    else:
        ev, tables, failed = evaluate_many(
            model, prof, paths, out_dir=Path(out_arg) if out_arg else None, workers=workers, ray=ray, force=force
        )
        if ev is None:
            raise typer.Exit(EXIT_ERROR)
    if predictions is not None:
        from proprio_logs._io import atomic_path

        for stem, table in tables.items():
            with atomic_path(predictions / f"{stem}.predictions.parquet") as tmp:
                table.write_parquet(tmp)
    result: dict = {"model": str(model), "metadata": json.loads(m.metadata.to_json()), "evaluation": ev.to_dict()}
    if plots is not None:
        stem = model.stem
        plot_confusion(
            ev.all,
            ev.classes,
            plots / f"{stem}-confusion.png",
            title=f"{stem}: all steps, accuracy {pct(ev.all.accuracy)}%",
        )
        plot_confusion(
            ev.core,
            ev.classes,
            plots / f"{stem}-confusion-core.png",
            title=f"{stem}: without near-transition steps, accuracy {pct(ev.core.accuracy)}%",
        )
    compared = []
    if others:
        from proprio_logs.learn.evaluate import evaluate_together

        compared = evaluate_together([m, *others], frames)
        result["compare"] = [{**e.to_dict(), "path": str(p)} for p, e in zip([model, *(compare or [])], compared)]
    rows = []
    if ablation:
        from proprio_logs.learn.evaluate import ablation as run_ablation

        train_frames = load_frames(list(train_recs or []), prof, "fusing training")
        if as_json:
            rows = run_ablation(train_frames, frames, prof, kind=m.metadata.kind, seed=seed, epochs=epochs)
        else:
            from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

            with progress_display(err, TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn()) as progress:
                task = progress.add_task("ablation", total=None)
                rows = run_ablation(
                    train_frames,
                    frames,
                    prof,
                    kind=m.metadata.kind,
                    seed=seed,
                    epochs=epochs,
                    on_group=lambda g: progress.update(task, description=f"ablation: training on {g}"),
                )
        result["ablation"] = [
            {
                "group": r.group,
                "n_attributes": r.n_attributes,
                "published": r.published,
                "evaluation": r.evaluation.to_dict(),
            }
            for r in rows
        ]
    if as_json:
        emit_json(result)
        if failed:
            raise typer.Exit(EXIT_ERROR)
        return
    print_report(model, m.metadata, ev, rows, len(train_recs or []), len(frames), compared)
    if failed:
        raise typer.Exit(EXIT_ERROR)


def register(app: typer.Typer) -> None:
    """Add ``evaluate``."""
    app.command("evaluate")(cli_errors(evaluate_cmd))
