"""CLI: ``proprio-logs diff-control`` (where the body disagreed with the control). Thin: parse,
call `proprio_logs.analyze.diff_control`, print with rich (or ``--json``), write the files asked for."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, not_annotated, out, warn
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, diff_dataset, no_dataset_options
from proprio_logs.cli._options import (
    ForceOpt,
    JsonOpt,
    ModelOpt,
    ProfileOpt,
    RecordingsArg,
    TimeSourceOpt,
    emit_json,
    wrote,
)
from proprio_logs.cli._progress import progress_bar

EXIT_DEVIATIONS = 1

JsonFileOpt = Annotated[Path | None, typer.Option("--json-file", help="Write the deviations as a JSON file (what --json prints).", dir_okay=False)]
CsvOpt = Annotated[Path | None, typer.Option("--csv", help="Write the deviations as a CSV file.", dir_okay=False)]


def _seconds(t_ns: int, t0_ns: int) -> str:
    return f"{(t_ns - t0_ns) / 1e9:.2f}"


def _print_deviations(path: Path, devs: list, t0: int) -> None:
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


def _report(rec: Path, res: Any, physical: bool, as_json: bool) -> int:
    """Warnings on stderr, the table and health on stdout (not with --json); the recording's t0."""
    from proprio_logs.fusion.labels import other_annotations

    lab = res.label
    if lab.ood is not None and lab.ood.flagged:
        warn(f"{rec}: {lab.ood.message()}")
    p = lab.predictions
    if p.commanded is None:
        warn(f"{rec}: no commanded activity (annotation topic absent): nothing to compare with")
    elif physical and res.physical is None:
        err.print(f"{rec.name}: no wheeled base, wheel velocities or IMU orientation: physical cross-check skipped",
                  highlight=False, soft_wrap=True)
    t0 = int(lab.recording.meta.start_ns or p.t_ns[0])
    if not as_json:
        _print_deviations(rec, res.deviations, t0)
        if p.commanded is not None:
            out.print(res.health.message(), highlight=False, soft_wrap=True)
            not_annotated(other_annotations(p.commanded, p.classes, 1.0 / lab.frame.rate_hz), "never a deviation")
    return t0


@cli_errors
def diff_control_command(
    recordings: RecordingsArg = None,
    model: ModelOpt = None,
    min_duration: Annotated[float, typer.Option("--min-duration", help="Shortest reported disagreement, seconds.", min=0.0)] = 0.5,
    as_json: JsonOpt = False,
    json_file: JsonFileOpt = None,
    csv_out: CsvOpt = None,
    clean: Annotated[
        Path | None,
        typer.Option("--clean", help="Write the fused frame(s) with deviating steps marked invalid and unannotated (.parquet; a folder for several recordings), for training."),
    ] = None,
    physical: Annotated[bool, typer.Option("--physical/--no-physical", help="Add the physical cross-check (wheel odometry vs IMU vs command) where the robot has wheels.")] = True,
    profile: ProfileOpt = None,
    force: ForceOpt = False,
    time_source: TimeSourceOpt = None,
    out_arg: Annotated[
        str | None,
        typer.Option("-o", "--output", help="A folder for the dataset: OUT/recording=<id>/part-0.parquet per recording, OUT/deviations.parquet (all, with a recording column), OUT/summary.parquet; resumable."),
    ] = None,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
) -> None:
    """Find where the body disagreed with the commanded activity. Exit 0: none, 1: some, 2: errors.

    --json prints every deviation as one JSON list on stdout (each with its recording);
    --json-file and --csv write them to files."""
    import json

    import polars as pl

    from proprio_logs._io import atomic_path, check_output, output_targets
    from proprio_logs.analyze import diff_control
    from proprio_logs.errors import OutputError, ProprioLogsError
    from proprio_logs.export.tables import deviation_records, deviations_frame
    from proprio_logs.fleet import expand_inputs
    from proprio_logs.ingest.formats import check_input

    paths = expand_inputs(recordings or [], from_list=from_list)
    ts = time_source.value if time_source else None
    if out_arg is not None:
        if clean is not None:
            raise OutputError("--clean writes one fused frame per recording; run it without -o OUT/.")
        return diff_dataset(paths, Path(out_arg), as_json=as_json, json_file=json_file, csv_out=csv_out, model=model,
                            profile=profile, min_duration_s=min_duration, physical=physical, time_source=ts,
                            workers=workers, ray=ray, force=force)
    no_dataset_options(workers, ray)
    for target in (json_file, csv_out):
        if target is not None:
            check_output(target, inputs=paths, force=force)
    clean_targets = output_targets(paths, clean, ".clean.parquet", force=force) if clean is not None else None
    failed = 0
    records: list[dict] = []
    frames: list[pl.DataFrame] = []
    announced: set[Path] = set()
    with progress_bar(len(paths), "checking") as track:
        for k, rec in enumerate(paths):
            try:
                check_input(rec)
                res = diff_control(rec, model=model, min_duration_s=min_duration, physical=physical, profile=profile,
                                   time_source=ts, progress=track.reading(rec.name))
                lab = res.label
                if lab.model_path not in announced:
                    how = "given" if model is not None else f"shipped default for profile {lab.profile.name!r}"
                    err.print(f"model: {lab.model_path} ({how})", highlight=False, soft_wrap=True)
                    announced.add(lab.model_path)
                t0 = _report(rec, res, physical, as_json)
                records += deviation_records(res.deviations, recording=str(rec), t0_ns=t0)
                frames.append(deviations_frame(res.deviations, recording=str(rec), t0_ns=t0))
                if clean_targets is not None:
                    from proprio_logs.fusion import write_frame

                    write_frame(res.cleaned, clean_targets[k])
                    dropped = int((~res.cleaned.valid).sum() - (~lab.frame.valid).sum())
                    wrote(clean_targets[k], f" ({dropped} steps dropped)")
            except (ProprioLogsError, OSError) as e:  # OSError: unreadable file (permissions, device)
                failed += 1
                err.print(f"[bold red]error:[/] {rec}: {e}", highlight=False, soft_wrap=True)
            track.advance(rec.name)
    if as_json:
        emit_json(records)
    if json_file is not None:
        with atomic_path(json_file) as tmp:
            tmp.write_text(json.dumps(records, indent=2) + "\n")
        wrote(json_file)
    if csv_out is not None:
        with atomic_path(csv_out) as tmp:
            (pl.concat(frames) if frames else deviations_frame([])).write_csv(tmp)
        wrote(csv_out)
    if failed:
        if len(paths) > 1:
            err.print(f"{failed} of {len(paths)} recording(s) failed.")
        raise typer.Exit(EXIT_ERROR)
    if records:
        raise typer.Exit(EXIT_DEVIATIONS)


def register(app: typer.Typer) -> None:
    """Add ``diff-control`` to ``app``."""
    app.command("diff-control")(diff_control_command)
