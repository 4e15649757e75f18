"""CLI: ``train`` (torch) and ``evaluate`` (onnxruntime; ``--ablation`` trains with torch)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, not_annotated, out, progress_bar, progress_display, warn
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, evaluate_many

Recs = Annotated[list[Path], typer.Argument(help="Recordings (.mcap, .bag, rosbag2 dir) or fused .parquet frames.", exists=True)]


def _pct(x: float | None) -> str:
    return "-" if x is None or x != x else f"{100 * x:.2f}"


def _attributes(profile, sensors: str | None) -> tuple[str, ...] | None:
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


def _load_frames(paths: list[Path], prof, what: str, **kw: Any) -> list:
    """`load_frames` file by file under a rich bar: messages read per file, files done."""
    from proprio_logs.learn.data import load_frames

    frames: list = []
    with progress_bar(len(paths), what) as track:
        for p in paths:
            frames += load_frames([p], prof, progress=track.reading(Path(p).name), **kw)
            track.advance(Path(p).name)
    return frames


def _epoch_progress(total: int, label: str):
    """A rich progress bar and the per-epoch callback that advances it."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    progress = progress_display(
        out,
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        transient=False,
    )
    task = progress.add_task(label, total=total, info="")

    def on_epoch(log) -> None:
        val = f"  val acc {100 * log.val_accuracy:.2f}%" if log.val_accuracy is not None else ""
        progress.update(task, advance=1, info=f"loss {log.loss:.4f}  train acc {100 * log.train_accuracy:.2f}%{val}")

    return progress, task, on_epoch


def train_cmd(
    recordings: Recs,
    profile: Annotated[str, typer.Option("--profile", "-p", help="Profile name or TOML path.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Model file to write (.onnx).")],
    model: Annotated[str, typer.Option("--model", "-m", help="lstm-ref | tcn (centred) | tcn-causal.")] = "tcn",
    sensors: Annotated[str | None, typer.Option(help="Comma-separated sensor groups (joint,imu,current, or IMU parts); default all.")] = None,
    trim: Annotated[float, typer.Option(help="Exclude training steps within this many seconds of a label change (0: keep all).")] = 0.0,
    val: Annotated[list[Path] | None, typer.Option("--val", help="Validation recordings (early stopping); repeatable.", exists=True)] = None,
    seed: Annotated[int, typer.Option(help="Random seed (reproducible on one machine).")] = 0,
    epochs: Annotated[int | None, typer.Option(help="Epochs (default: the model kind's, 20 for lstm-ref, 30 for tcn).")] = None,
    window: Annotated[int | None, typer.Option("--window", help="Grid steps per input (default: the kind's, 5 for lstm-ref, 31 for tcn; odd for tcn/tcn-causal).")] = None,
    force: Annotated[bool, typer.Option(help="Replace an existing output file.")] = False,
) -> None:
    """Train an activity model on recordings (split by file) and write it as one .onnx file."""
    from proprio_logs._io import check_output
    from proprio_logs.learn.metadata import model_kind
    from proprio_logs.profiles import load_profile

    prof = load_profile(profile)
    kind = model_kind(model)
    if window is not None:
        from proprio_logs.learn.metadata import check_window

        check_window(model, window)
    val = list(val or [])
    check_output(output, inputs=[*recordings, *val], force=force)
    attrs = _attributes(prof, sensors)
    frames = _load_frames(recordings, prof, "fusing", trim_s=trim if trim > 0 else None)
    val_frames = _load_frames(val, prof, "fusing validation") if val else []
    for f in frames + val_frames:
        for w in f.warnings:
            warn(f"{Path(f.source).name}: {w}")
    from proprio_logs.learn.artifact import save_model
    from proprio_logs.learn.train import train

    n_ep = epochs or kind.epochs
    progress, _, on_epoch = _epoch_progress(n_ep, f"train {model}")
    with progress:
        res = train(
            frames,
            prof,
            kind=model,
            attributes=attrs,
            val_frames=val_frames,
            seed=seed,
            epochs=epochs,
            exclude_near_transition=trim > 0,
            trim_s=trim if trim > 0 else None,
            on_epoch=on_epoch,
            window=window,
        )
    save_model(res.model, res.metadata, output, res.stats)
    _report_not_annotated(frames, prof)
    m = res.metadata
    out.print(
        f"wrote [bold]{output}[/]: {m.kind} ({'causal' if m.causal else 'centred'}, window {m.window}), "
        f"{len(m.attributes)} attributes, {res.n_train} training windows from {len(frames)} recordings, "
        f"{len(res.history)} epochs in {res.seconds:.1f} s"
        + (f", best val acc {_pct(m.metrics.get('val_accuracy'))}%" if "val_accuracy" in m.metrics else "")
    )


def _report_not_annotated(frames: list, prof) -> None:
    from proprio_logs.fusion.labels import other_annotations

    total: dict[str, float] = {}
    for f in frames:
        if "commanded" in f.df.columns:
            for lab, sec in other_annotations(f.df["commanded"].to_list(), prof.classes, 1.0 / f.rate_hz).items():
                total[lab] = total.get(lab, 0.0) + sec
    not_annotated(dict(sorted(total.items(), key=lambda kv: -kv[1])), "not trained on")


def _scores_table(ev, title: str):
    from rich.table import Table

    t = Table(title=title, title_justify="left")
    t.add_column("class")
    t.add_column("steps", justify="right")
    t.add_column("acc % (all)", justify="right")
    t.add_column("steps core", justify="right")
    t.add_column("acc % (core)", justify="right")
    for c in ev.classes:
        t.add_row(c, str(ev.all.per_class_n[c]), _pct(ev.all.per_class_accuracy[c]), str(ev.core.per_class_n[c]), _pct(ev.core.per_class_accuracy[c]))
    t.add_section()
    t.add_row("[bold]overall", str(ev.all.n), f"[bold]{_pct(ev.all.accuracy)}", str(ev.core.n), f"[bold]{_pct(ev.core.accuracy)}")
    t.add_row("macro-F1", "", _pct(ev.all.macro_f1), "", _pct(ev.core.macro_f1))
    if ev.near is not None:
        t.add_row("near transitions", str(ev.near.n), _pct(ev.near.accuracy), "", "")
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
    model: Annotated[Path, typer.Argument(help="Model file (.onnx) written by 'proprio-logs train'.", exists=True, dir_okay=False)],
    recordings: Annotated[
        list[Path] | None,
        typer.Argument(help="Recordings (.mcap, .bag, rosbag2 dir), fused .parquet frames, folders searched for recordings, or globs.", show_default=False),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the numbers as JSON on stdout.")] = False,
    plots: Annotated[Path | None, typer.Option(help="Write confusion-matrix PNGs into this folder.")] = None,
    predictions: Annotated[Path | None, typer.Option(help="Write each recording's predictions (.parquet) into this folder.")] = None,
    ablation: Annotated[bool, typer.Option(help="Train per sensor group and IMU part on --train and compare (the method's study).")] = False,
    train_recs: Annotated[list[Path] | None, typer.Option("--train", help="Training recordings for --ablation; repeatable.", exists=True)] = None,
    seed: Annotated[int, typer.Option(help="Seed for --ablation training.")] = 0,
    epochs: Annotated[int | None, typer.Option(help="Epochs for --ablation training (default: the model kind's).")] = None,
    profile: Annotated[str | None, typer.Option("--profile", "-p", help="Profile name or .toml (default: the one the model carries); must be the one it was trained with.")] = None,
    out_arg: Annotated[str | None, typer.Option("-o", "--output", help="A folder for the dataset of predictions: OUT/recording=<id>/part-0.parquet + OUT/summary.parquet; resumable.")] = None,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    force: Annotated[bool, typer.Option("--force", help="With -o: redo recordings whose part is unchanged.")] = False,
) -> None:
    """Accuracy, per-class accuracy, macro-F1 and confusion of a model, with and without near-transition
    steps; per recording and pooled. Recordings run on --workers processes or --ray (not with --ablation)."""
    from proprio_logs.errors import ModelError
    from proprio_logs.learn.data import near_transition
    from proprio_logs.learn.evaluate import evaluate, plot_confusion, predictions_table
    from proprio_logs.learn.inference import open_model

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
        frames = _load_frames(paths, prof, "fusing")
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
        plot_confusion(ev.all, ev.classes, plots / f"{stem}-confusion.png", title=f"{stem}: all steps, accuracy {_pct(ev.all.accuracy)}%")
        plot_confusion(ev.core, ev.classes, plots / f"{stem}-confusion-core.png", title=f"{stem}: without near-transition steps, accuracy {_pct(ev.core.accuracy)}%")
    rows = []
    if ablation:
        from proprio_logs.learn.evaluate import ablation as run_ablation

        train_frames = _load_frames(list(train_recs or []), prof, "fusing training")
        if as_json:
            rows = run_ablation(train_frames, frames, prof, kind=m.metadata.kind, seed=seed, epochs=epochs)
        else:
            from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

            with progress_display(out, TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn()) as progress:
                task = progress.add_task("ablation", total=None)
                rows = run_ablation(
                    train_frames, frames, prof, kind=m.metadata.kind, seed=seed, epochs=epochs,
                    on_group=lambda g: progress.update(task, description=f"ablation: training on {g}"),
                )
        result["ablation"] = [
            {"group": r.group, "n_attributes": r.n_attributes, "published": r.published, "evaluation": r.evaluation.to_dict()} for r in rows
        ]
    if as_json:
        typer.echo(json.dumps(result, indent=2, allow_nan=True))
        if failed:
            raise typer.Exit(EXIT_ERROR)
        return
    md = m.metadata
    out.print(
        f"[bold]{model.name}[/]: {md.kind}, profile {md.profile_name}, {'causal' if md.causal else 'centred'} window {md.window}, "
        f"{len(ev.recordings)} recordings, coverage {_pct(ev.coverage)}% of labelled steps"
    )
    if len(ev.recordings) > 1:
        out.print(_recordings_table(ev))
    out.print(_scores_table(ev, "Accuracy (core: steps near a transition removed)"))
    not_annotated(ev.other_annotations_s, "not scored")
    out.print(_confusion_table(ev.all, ev.classes, "Confusion, all steps"))
    if rows:
        from rich.table import Table

        t = Table(title=f"Ablation ({md.kind}, trained on {len(train_recs or [])} recordings, tested on {len(frames)})", title_justify="left")
        for col, just in (("input", "left"), ("attributes", "right"), ("acc % (all)", "right"), ("acc % (core)", "right"), ("acc % (near transitions)", "right"), ("macro-F1 % (all)", "right"), ("published %", "right")):
            t.add_column(col, justify=just)
        for r in rows:
            e = r.evaluation
            t.add_row(r.group, str(r.n_attributes), _pct(e.all.accuracy), _pct(e.core.accuracy), _pct(e.near.accuracy if e.near else None), _pct(e.all.macro_f1), f"{r.published:.2f}" if r.published else "-")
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
        t.add_row(r["recording"], str(r["n"]), _pct(r["accuracy"]), _pct(r["accuracy_core"]))
    return t


def register(app: typer.Typer) -> None:
    """Add ``train`` and ``evaluate``."""
    app.command("train")(cli_errors(train_cmd))
    app.command("evaluate")(cli_errors(evaluate_cmd))
