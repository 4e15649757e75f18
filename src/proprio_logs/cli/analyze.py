"""CLI: ``proprio-logs label`` (what the body did, per step) and ``proprio-logs diff-control``
(where it disagreed with the control). Thin: parse, call `proprio_logs.analyze`, print with rich."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, diff_dataset, label_dataset, no_dataset_options, wants_dataset
from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, not_annotated, out, progress_bar, warn
from proprio_logs.types import TimeSource as TimeSourceOpt

EXIT_DEVIATIONS = 1

RecordingsArg = Annotated[
    list[Path] | None,
    typer.Argument(help="Recordings (.mcap, .bag, rosbag2 folder), folders searched for them, or globs.", show_default=False),
]
ModelOpt = Annotated[
    Path | None,
    typer.Option("--model", "-m", help="Model .onnx (default: the shipped model of the recording's profile)."),
]
ProfileOpt = Annotated[
    str | None, typer.Option("--profile", "-p", help="Profile name or .toml (default: the one the model carries, or the matching shipped one); with --model, must be the one it was trained with.")
]


def _default_output(rec: Path, suffix: str) -> Path:
    """``<rec>.labels.parquet`` beside the input (for a rosbag2 folder: beside the folder)."""
    rec = Path(rec)
    stem = rec.name[: -len(rec.suffix)] if rec.suffix and not rec.is_dir() else rec.name
    return rec.with_name(f"{stem}{suffix}")


def _targets(recordings: list[Path], output: Path | None, suffix: str, force: bool) -> list[Path]:
    """One checked output per recording: -o for one, ``-o DIR/<stem>...`` or beside each input."""
    from proprio_logs._io import check_output
    from proprio_logs.errors import OutputError

    if output is not None and len(recordings) > 1 and not output.is_dir():
        raise OutputError(
            f"With {len(recordings)} recordings, -o must be an existing folder (one output per recording); got {output}."
        )
    if output is None:
        targets = [_default_output(r, suffix) for r in recordings]
    elif output.is_dir() and not (output / "metadata.yaml").is_file():  # a folder of outputs, not a rosbag2 output
        targets = [output / _default_output(r, suffix).name for r in recordings]
    else:
        targets = [output]
    dup = sorted({t.name for t in targets if targets.count(t) > 1})
    if dup:
        raise OutputError(f"Recordings would share the output name(s) {dup}; label them separately.")
    for t in targets:
        check_output(t, inputs=recordings, force=force)
    return targets


def _fail(path: Path, e: Exception) -> None:
    err.print(f"[bold red]error:[/] {path}: {e}", highlight=False, soft_wrap=True)


def _seconds(t_ns: int, t0_ns: int) -> str:
    return f"{(t_ns - t0_ns) / 1e9:.2f}"


def _explain_unknown(s: Any) -> None:
    """Why steps are unknown: no full model window, or a sensor value missing on the grid."""
    parts = []
    if s.unknown_no_window_s:
        parts.append(f"{s.unknown_no_window_s:.1f} s without a full model window (recording edges, next to gaps)")
    if s.unknown_missing_s:
        parts.append(f"{s.unknown_missing_s:.1f} s with a sensor value missing on the grid")
    if parts:
        out.print("unknown: " + "; ".join(parts), soft_wrap=True)


def _print_label_summary(res: Any, target: Path) -> None:
    from rich.table import Table

    from proprio_logs.analyze.label import summarize

    s = summarize(res.predictions, res.frame)
    total = sum(s.seconds.values()) or 1.0
    table = Table(title=f"{res.recording.meta.path.name}: predicted activity", title_justify="left")
    table.add_column("activity")
    table.add_column("seconds", justify="right")
    table.add_column("share", justify="right")
    for name, sec in s.seconds.items():
        table.add_row(name, f"{sec:.1f}", f"{100 * sec / total:.1f}%")
    out.print(table)
    _explain_unknown(s)
    not_annotated(s.other_annotations_s, "not counted in the agreement")
    if s.agreement is not None:
        out.print(
            f"agreement with the commanded activity: [bold]{100 * s.agreement:.1f}%[/] of {s.annotated_steps} annotated steps",
            soft_wrap=True,
        )
    elif res.predictions.commanded is not None and any(c is not None for c in res.predictions.commanded):
        out.print("no labelled step has a commanded activity to compare with (every annotated step is unknown)")
    else:
        out.print("no commanded activity in this recording (no annotations to compare with)")
    if res.online and res.latency_ns is not None and len(res.latency_ns):
        import numpy as np

        lat = res.latency_ns / 1e3
        out.print(
            f"online: per-step latency median {np.median(lat):.0f} µs, p99 {np.percentile(lat, 99):.0f} µs, "
            f"max {lat.max():.0f} µs over {len(lat)} steps; "
            f"{'equal to' if res.batch_agrees else '[red]DIFFERENT from[/]'} the batch path "
            f"(max |Δp| {res.batch_max_diff:.1e})",
            soft_wrap=True,
        )
    out.print(f"wrote {target}", highlight=False, soft_wrap=True)


def _write_labels(res: Any, rec: Path, target: Path, force: bool, check: Any) -> None:
    """A table, or a labelled copy of the recording with the deviations diff-control would report."""
    from proprio_logs.analyze.control import weigh_deviations
    from proprio_logs.export.annotated import annotated_kind, write_annotated
    from proprio_logs.export.tables import write_predictions

    if annotated_kind(target) is None:
        write_predictions(res.predictions, target, inputs=[rec], force=force)
        return
    devs = weigh_deviations(res, check)[0] if res.predictions.commanded is not None else None
    write_annotated(rec, target, res.predictions, devs, force=force)


@cli_errors
def label_command(
    recordings: RecordingsArg = None,
    model: ModelOpt = None,
    out_arg: Annotated[
        str | None,
        typer.Option("-o", "--output", help="A folder (ending in '/', an existing folder, or with several inputs): the dataset OUT/recording=<id>/part-0.parquet + OUT/summary.parquet, resumable. Or one output .parquet, .csv, or a copy of the input with /activity/{predicted,probabilities,deviation}: .mcap, .bag (from a .bag), a rosbag2 folder (from rosbag2; a path without extension). Default <rec>.labels.parquet beside each input."),
    ] = None,
    online: Annotated[bool, typer.Option("--online", help="Run the streaming path (synchroniser + causal model, step by step) and report per-step latency.")] = False,
    profile: ProfileOpt = None,
    force: Annotated[bool, typer.Option("--force", help="Replace existing outputs.")] = False,
    time_source: Annotated[TimeSourceOpt | None, typer.Option("--time-source", help="Reading times from the header stamp (default, else log time), the log time or the publish time.")] = None,
    physical: Annotated[bool, typer.Option("--physical/--no-physical", help="Report where wheel odometry and the IMU show the body doing other than commanded (wheeled robots).")] = True,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    follow: Annotated[bool, typer.Option("--follow", help="The MCAP is still being written (a robot still recording): read it as it grows, like tail -f, until its writer closes it, --idle seconds without growth, or Ctrl-C; then label what arrived and write the outputs.")] = False,
    idle: Annotated[float | None, typer.Option("--idle", min=0.1, help="With --follow: stop after this many seconds without new data.")] = None,
) -> None:
    """Label every grid step with the activity the body performed."""
    from proprio_logs.analyze.control import label_checked
    from proprio_logs.ingest.follow import Follow
    from proprio_logs.fleet import expand_inputs
    from proprio_logs.errors import OutputError, ProprioLogsError
    from proprio_logs.export.annotated import annotated_kind, check_annotated
    from proprio_logs.export.tables import TABLE_SUFFIXES

    paths = expand_inputs(recordings or [], from_list=from_list)
    if wants_dataset(out_arg, len(paths)):
        return label_dataset(paths, Path(str(out_arg)), model=model, profile=profile, online=online,
                             time_source=time_source.value if time_source else None, physical=physical,
                             workers=workers, ray=ray, force=force)
    no_dataset_options(workers, ray)
    if follow and len(paths) != 1:
        raise typer.BadParameter("--follow follows one recording; give one MCAP file.")
    recordings, output = paths, Path(out_arg) if out_arg else None
    suffix = ".labels.parquet"
    if output is not None and not output.is_dir() and annotated_kind(output) is None:
        if output.suffix.lower() not in TABLE_SUFFIXES:
            raise OutputError(
                f"Output {output} has extension {output.suffix or '(none)'!r}; expected .parquet, .csv, .mcap, "
                ".bag or a rosbag2 folder (a path without extension)."
            )
    targets = _targets(recordings, output, suffix, force)
    for rec, target in zip(recordings, targets):
        if rec.exists() and annotated_kind(target) is not None:
            check_annotated(rec, target)
    failed = 0
    announced: set[Path] = set()
    with progress_bar(len(recordings), "labelling") as track:
        for rec, target in zip(recordings, targets):
            try:
                if not rec.exists():
                    raise ProprioLogsError(f"Recording {rec} does not exist.")
                lc = label_checked(rec, model=model, online=online, profile=profile,
                                   time_source=time_source.value if time_source else None,
                                   physical=physical, progress=track.reading(rec.name),
                                   follow=Follow(idle) if follow else None)
                res, check = lc.label, lc.check
                if res.model_path not in announced:
                    how = "given" if model is not None else f"shipped default for profile {res.profile.name!r}"
                    err.print(f"model: {res.model_path} ({how})", highlight=False, soft_wrap=True)
                    announced.add(res.model_path)
                for w in res.warnings:
                    warn(f"{rec}: {w}")
                if lc.check_skipped:  # an optional check must not fail the labels
                    warn(f"{rec}: {lc.check_skipped}")
                _write_labels(res, rec, target, force, check)
                _print_label_summary(res, target)
                if check is not None and check.deviations:
                    _print_body_check(rec, check.deviations, int(res.recording.meta.start_ns or res.predictions.t_ns[0]))
            except (ProprioLogsError, OSError) as e:  # OSError: unreadable file (permissions, device)
                failed += 1
                _fail(rec, e)
            track.advance(rec.name)
    if failed:
        if len(recordings) > 1:
            err.print(f"{failed} of {len(recordings)} recording(s) failed.")
        raise typer.Exit(EXIT_ERROR)


def _print_body_check(path: Path, devs: list, t0: int) -> None:
    """The physical cross-check's findings under `label`'s summary: where the body did other
    than commanded the classifier's labels can be wrong (it learnt commanded motion only)."""
    for d in devs:
        out.print(
            f"[bold red]body check:[/] {_seconds(d.start_ns, t0)}-{_seconds(d.end_ns, t0)} s: body "
            f"[bold]{d.observed}[/], commanded {d.commanded} ({d.kind}, from wheel odometry against the IMU)",
            soft_wrap=True,
        )
    out.print(
        f"the labels above are the classifier's alone; [bold]proprio-logs diff-control {path}[/] weighs both",
        highlight=False, soft_wrap=True,
    )


def _print_deviations(path: Path, devs: list, t0: int, physical: bool | None) -> None:
    from rich.table import Table

    if not devs:
        out.print(f"{path.name}: no deviation between control and body", soft_wrap=True)
        return
    table = Table(title=f"{path.name}: {len(devs)} deviation(s) (s from recording start)", title_justify="left")
    seq = any(d.observed_sequence not in ((), (d.observed,)) for d in devs)
    for col in ("start", "end", "dur", "commanded", "observed", "conf", "kind", *(("sequence",) if seq else ())):
        right = col in ("start", "end", "dur", "conf")
        table.add_column(col, justify="right" if right else "left", no_wrap=col != "sequence", overflow="fold")
    colour = {"interference": "red", "ignored-command": "yellow", "stalled": "magenta"}
    for d in devs:
        table.add_row(
            _seconds(d.start_ns, t0), _seconds(d.end_ns, t0), f"{d.duration_s:.1f}", d.commanded, d.observed,
            f"{d.confidence:.2f}", f"[{colour.get(d.kind, 'white')}]{d.kind}[/]",
            *((">".join(d.observed_sequence),) if seq else ()),
        )
    out.print(table)


def _print_not_annotated(lab: Any) -> None:
    from proprio_logs.fusion.labels import other_annotations

    p = lab.predictions
    if p.commanded is not None:
        not_annotated(other_annotations(p.commanded, p.classes, 1.0 / lab.frame.rate_hz), "never a deviation")


def _deviation_records(path: Path, devs: list, t0: int) -> list[dict]:
    return [
        {
            "recording": str(path),
            "start_ns": d.start_ns,
            "end_ns": d.end_ns,
            "start_s": (d.start_ns - t0) / 1e9,
            "end_s": (d.end_ns - t0) / 1e9,
            "duration_s": d.duration_s,
            "commanded": d.commanded,
            "observed": d.observed,
            "observed_sequence": list(d.observed_sequence),
            "confidence": None if d.confidence != d.confidence else d.confidence,
            "kind": d.kind,
        }
        for d in devs
    ]


@cli_errors
def diff_control_command(
    recordings: RecordingsArg = None,
    model: ModelOpt = None,
    min_duration: Annotated[float, typer.Option("--min-duration", help="Shortest reported disagreement, seconds.", min=0.0)] = 0.5,
    json_out: Annotated[Path | None, typer.Option("--json", help="Write the deviations as JSON ('-' for stdout).")] = None,
    csv_out: Annotated[Path | None, typer.Option("--csv", help="Write the deviations as CSV.")] = None,
    clean: Annotated[
        Path | None,
        typer.Option("--clean", help="Write the fused frame(s) with deviating steps marked invalid and unannotated (.parquet; a folder for several recordings), for training."),
    ] = None,
    physical: Annotated[bool, typer.Option("--physical/--no-physical", help="Add the physical cross-check (wheel odometry vs IMU vs command) where the robot has wheels.")] = True,
    profile: ProfileOpt = None,
    force: Annotated[bool, typer.Option("--force", help="Replace existing outputs.")] = False,
    time_source: Annotated[TimeSourceOpt | None, typer.Option("--time-source", help="Reading times from the header stamp (default, else log time), the log time or the publish time.")] = None,
    out_arg: Annotated[
        str | None,
        typer.Option("-o", "--output", help="A folder for the dataset: OUT/recording=<id>/part-0.parquet per recording, OUT/deviations.parquet (all, with a recording column), OUT/summary.parquet; resumable."),
    ] = None,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
) -> None:
    """Find where the body disagreed with the commanded activity. Exit 0: none, 1: some, 2: errors."""
    import polars as pl

    from proprio_logs._io import atomic_path, check_output
    from proprio_logs.analyze import diff_control
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.export.tables import deviations_frame

    from proprio_logs.errors import OutputError
    from proprio_logs.fleet import expand_inputs

    paths = expand_inputs(recordings or [], from_list=from_list)
    if out_arg is not None:
        if clean is not None:
            raise OutputError("--clean writes one fused frame per recording; run it without -o OUT/.")
        return diff_dataset(paths, Path(out_arg), json_out=json_out, csv_out=csv_out, model=model, profile=profile,
                            min_duration_s=min_duration, physical=physical,
                            time_source=time_source.value if time_source else None,
                            workers=workers, ray=ray, force=force)
    no_dataset_options(workers, ray)
    recordings = paths
    if json_out is not None and str(json_out) != "-":
        check_output(json_out, inputs=recordings, force=force)
    if csv_out is not None:
        check_output(csv_out, inputs=recordings, force=force)
    clean_targets = _targets(recordings, clean, ".clean.parquet", force) if clean is not None else None
    failed = 0
    found = 0
    records: list[dict] = []
    frames: list[pl.DataFrame] = []
    announced: set[Path] = set()
    quiet = json_out is not None and str(json_out) == "-"
    with progress_bar(len(recordings), "checking") as track:
        for k, rec in enumerate(recordings):
            try:
                if not rec.exists():
                    raise ProprioLogsError(f"Recording {rec} does not exist.")
                res = diff_control(rec, model=model, min_duration_s=min_duration, physical=physical, profile=profile,
                                   time_source=time_source.value if time_source else None,
                                   progress=track.reading(rec.name))
                lab = res.label
                if lab.model_path not in announced:
                    how = "given" if model is not None else f"shipped default for profile {lab.profile.name!r}"
                    err.print(f"model: {lab.model_path} ({how})", highlight=False, soft_wrap=True)
                    announced.add(lab.model_path)
                if lab.ood is not None and lab.ood.flagged:
                    warn(f"{rec}: {lab.ood.message()}")
                if lab.predictions.commanded is None:
                    warn(f"{rec}: no commanded activity (annotation topic absent): nothing to compare with")
                elif physical and res.physical is None:
                    err.print(
                        f"{rec.name}: no wheeled base, wheel velocities or IMU orientation: physical cross-check skipped",
                        highlight=False, soft_wrap=True,
                    )
                t0 = int(lab.recording.meta.start_ns or lab.predictions.t_ns[0])
                if not quiet:
                    _print_deviations(rec, res.deviations, t0, res.physical is not None)
                    if lab.predictions.commanded is not None:
                        out.print(res.health.message(), highlight=False, soft_wrap=True)
                    _print_not_annotated(lab)
                found += len(res.deviations)
                records += _deviation_records(rec, res.deviations, t0)
                frames.append(deviations_frame(res.deviations, source=str(rec)))
                if clean_targets is not None:
                    from proprio_logs.fusion import write_frame

                    write_frame(res.cleaned, clean_targets[k])
                    dropped = int((~res.cleaned.valid).sum() - (~lab.frame.valid).sum())
                    err.print(f"wrote {clean_targets[k]} ({dropped} steps dropped)", highlight=False, soft_wrap=True)
            except (ProprioLogsError, OSError) as e:  # OSError: unreadable file (permissions, device)
                failed += 1
                _fail(rec, e)
            track.advance(rec.name)
    if json_out is not None:
        text = json.dumps(records, indent=2)
        if str(json_out) == "-":
            typer.echo(text)
        else:
            with atomic_path(json_out) as tmp:
                tmp.write_text(text + "\n")
    if csv_out is not None:
        table = pl.concat(frames) if frames else deviations_frame([])
        with atomic_path(csv_out) as tmp:
            table.write_csv(tmp)
    if failed:
        if len(recordings) > 1:
            err.print(f"{failed} of {len(recordings)} recording(s) failed.")
        raise typer.Exit(EXIT_ERROR)
    if found:
        raise typer.Exit(EXIT_DEVIATIONS)


def register(app: typer.Typer) -> None:
    """Add ``label`` and ``diff-control`` to ``app``."""
    app.command("label")(label_command)
    app.command("diff-control")(diff_control_command)
