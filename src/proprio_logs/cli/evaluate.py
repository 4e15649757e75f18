"""CLI: ``proprio-logs evaluate`` (onnxruntime; ``--ablation`` trains with torch). Thin: parse,
call `proprio_logs.learn.evaluate`, print the tables (or ``--json``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, not_annotated, out, progress_display, warn
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, evaluate_many
from proprio_logs.cli._frames import load_frames, pct
from proprio_logs.cli._options import emit_json


def _scores_table(ev, title: str):
    from rich.table import Table

    t = Table(title=title, title_justify="left")
    t.add_column("class")
    t.add_column("steps", justify="right")
    t.add_column("acc % (all)", justify="right")
    t.add_column("steps core", justify="right")
    t.add_column("acc % (core)", justify="right")
    for c in ev.classes:
        t.add_row(c, str(ev.all.per_class_n[c]), pct(ev.all.per_class_accuracy[c]), str(ev.core.per_class_n[c]), pct(ev.core.per_class_accuracy[c]))
    t.add_section()
    t.add_row("[bold]overall", str(ev.all.n), f"[bold]{pct(ev.all.accuracy)}", str(ev.core.n), f"[bold]{pct(ev.core.accuracy)}")
    t.add_row("macro-F1", "", pct(ev.all.macro_f1), "", pct(ev.core.macro_f1))
    if ev.near is not None:
        t.add_row("near transitions", str(ev.near.n), pct(ev.near.accuracy), "", "")
    return t


def _confusion_table(scores, classes, title: str):
    from rich.table import Table

    short = {c: c.replace("rotate_", "rot_") for c in classes}
    t = Table(title=title, title_justify="left")
    t.add_column("commanded ↓ predicted →", no_wrap=True)
    for c in classes:
        t.add_column(short[c], justify="right")
    for i, c in enumerate(classes):
        row = scores.confusion[i]
        t.add_row(c, *[f"[bold]{v}[/]" if i == j else (str(v) if v else "[dim]0[/]") for j, v in enumerate(row)])
    return t


def evaluate_cmd(
    model: Annotated[Path, typer.Argument(help="Model file (.onnx) written by 'proprio-logs train'.", dir_okay=False)],
    recordings: Annotated[
        list[Path] | None,
        typer.Argument(help="Recordings (.mcap, .bag, rosbag2 dir), fused .parquet frames, folders searched for recordings, or globs.", show_default=False),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the numbers as one JSON object on stdout (model, metadata, evaluation, ablation).")] = False,
    plots: Annotated[Path | None, typer.Option(help="Write confusion-matrix PNGs into this folder.")] = None,
    predictions: Annotated[Path | None, typer.Option(help="Write each recording's predictions (.parquet) into this folder.")] = None,
    ablation: Annotated[bool, typer.Option(help="Train per sensor group and IMU part on --train and compare (the method's study).")] = False,
    train_recs: Annotated[list[Path] | None, typer.Option("--train", help="Training recordings for --ablation; repeatable.")] = None,
    seed: Annotated[int, typer.Option(help="Seed for --ablation training.")] = 0,
    epochs: Annotated[int | None, typer.Option(help="Epochs for --ablation training (default: the model kind's).")] = None,
    profile: Annotated[str | None, typer.Option("--profile", "-p", help="Profile name or .toml (default: the one the model carries); must be the one it was trained with.")] = None,
    out_arg: Annotated[str | None, typer.Option("-o", "--output", help="A folder for the dataset of predictions: OUT/recording=<id>/part-0.parquet + OUT/summary.parquet; resumable.")] = None,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    force: Annotated[bool, typer.Option("--force", help="Replace existing outputs (with -o: redo recordings whose part is unchanged).")] = False,
    early: Annotated[bool, typer.Option("--early", help="Accuracy against readings since each segment began (segment models) or since the command changed (per-step models); --plots writes its PNG.")] = False,
) -> None:
    """Accuracy, per-class accuracy, macro-F1 and confusion of a model, with and without near-transition
    steps; per recording and pooled. Recordings run on --workers processes or --ray (not with --ablation)."""
    from proprio_logs.errors import ModelError
    from proprio_logs.learn.data import near_transition
    from proprio_logs.learn.evaluate import evaluate, plot_confusion, predictions_table
    from proprio_logs.learn.inference import open_model

    if early:
        from proprio_logs.fleet import expand_inputs
        from proprio_logs.learn.early import early_table, evaluate_early, plot_early

        curve = evaluate_early(model, expand_inputs(recordings or [], from_list=from_list), profile=profile)
        if plots is not None:
            plots.mkdir(parents=True, exist_ok=True)
            plot_early([curve], plots / f"{model.stem}-early.png", title=f"{model.stem}: accuracy after n readings")
        emit_json({"model": str(model), "early": curve.to_dict()}) if as_json else out.print(early_table(curve), highlight=False)
        return
    m = open_model(model, profile)
    prof = m.profile
    for w in m.warnings:
        warn(w)
    if ablation and not train_recs:
        raise ModelError("--ablation needs training recordings: pass them with --train REC (repeatable).")
    for d in (plots, predictions):
        if d is not None:
            d.mkdir(parents=True, exist_ok=True)
    from proprio_logs.fleet import expand_inputs

    paths = expand_inputs(recordings or [], from_list=from_list)
    failed, frames = 0, []
    if ablation:  # the study retrains on the test frames' attributes: they stay in this process
        frames = load_frames(paths, prof, "fusing")
        ev, preds = evaluate(m, frames)
        tables = {Path(f.source).stem or "recording": predictions_table(p, near_transition(f)) for f, p in zip(frames, preds)}
    else:
        ev, tables, failed = evaluate_many(model, prof, paths, out_dir=Path(out_arg) if out_arg else None,
                                           workers=workers, ray=ray, force=force)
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
        plot_confusion(ev.all, ev.classes, plots / f"{stem}-confusion.png", title=f"{stem}: all steps, accuracy {pct(ev.all.accuracy)}%")
        plot_confusion(ev.core, ev.classes, plots / f"{stem}-confusion-core.png", title=f"{stem}: without near-transition steps, accuracy {pct(ev.core.accuracy)}%")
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
                    train_frames, frames, prof, kind=m.metadata.kind, seed=seed, epochs=epochs,
                    on_group=lambda g: progress.update(task, description=f"ablation: training on {g}"),
                )
        result["ablation"] = [
            {"group": r.group, "n_attributes": r.n_attributes, "published": r.published, "evaluation": r.evaluation.to_dict()} for r in rows
        ]
    if as_json:
        emit_json(result)
        if failed:
            raise typer.Exit(EXIT_ERROR)
        return
    md = m.metadata
    out.print(
        f"[bold]{model.name}[/]: {md.kind}, profile {md.profile_name}, {'causal' if md.causal else 'centred'} window {md.window}, "
        f"{len(ev.recordings)} recordings, coverage {pct(ev.coverage)}% of labelled steps"
    )
    if len(ev.recordings) > 1:
        out.print(_recordings_table(ev))
    out.print(_scores_table(ev, "Accuracy (core: steps near a transition removed)"))
    not_annotated(ev.other_annotations_s, "not scored")
    out.print(_confusion_table(ev.all, ev.classes, "Confusion, all steps"))
    if rows:
        from rich.table import Table

        t = Table(title=f"Ablation ({md.kind}, trained on {len(train_recs or [])} recordings, tested on {len(frames)})", title_justify="left")
        just: Any
        for col, just in (("input", "left"), ("attributes", "right"), ("acc % (all)", "right"), ("acc % (core)", "right"), ("acc % (near transitions)", "right"), ("macro-F1 % (all)", "right"), ("published %", "right")):
            t.add_column(col, justify=just)
        for r in rows:
            e = r.evaluation
            t.add_row(r.group, str(r.n_attributes), pct(e.all.accuracy), pct(e.core.accuracy), pct(e.near.accuracy if e.near else None), pct(e.all.macro_f1), f"{r.published:.2f}" if r.published else "-")
        out.print(t)
    if failed:
        raise typer.Exit(EXIT_ERROR)


def _recordings_table(ev):
    """Per-recording accuracy under the pooled figures."""
    from rich.table import Table

    t = Table(title="Per recording", title_justify="left")
    for col in ("recording", "steps", "acc % (all)", "acc % (core)"):
        t.add_column(col, justify="left" if col == "recording" else "right")
    for r in ev.recordings:
        t.add_row(r["recording"], str(r["n"]), pct(r["accuracy"]), pct(r["accuracy_core"]))
    return t


def register(app: typer.Typer) -> None:
    """Add ``evaluate``."""
    app.command("evaluate")(cli_errors(evaluate_cmd))
