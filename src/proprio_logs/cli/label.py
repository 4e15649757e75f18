"""CLI: ``proprio-logs label`` (what the body did, per step). Thin: parse, call
`proprio_logs.analyze.control.label_checked`, write, print with rich (or ``--json``)."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, not_annotated, out, warn
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, label_dataset, no_dataset_options, wants_dataset
from proprio_logs.cli._options import (
    ForceOpt,
    JsonOpt,
    ModelOpt,
    ProfileOpt,
    RecordingsArg,
    TimeSourceOpt,
    emit_json,
    one_or_many,
    wrote,
)
from proprio_logs.cli._progress import progress_bar

OUTPUT_HELP = (
    "A folder (ending in '/', an existing folder, or with several inputs): the dataset OUT/recording=<id>/part-0.parquet "
    "+ OUT/summary.parquet, resumable. Or one output .parquet, .csv, or a copy of the input with "
    "/activity/{predicted,probabilities,deviation}: .mcap, .bag (from a .bag), a rosbag2 folder (from rosbag2; a path "
    "without extension). Default <rec>.labels.parquet beside each input."
)


def _seconds(t_ns: int, t0_ns: int) -> str:
    return f"{(t_ns - t0_ns) / 1e9:.2f}"


def _print_summary(res: Any, s: Any) -> None:
    from rich.table import Table

    total = sum(s.seconds.values()) or 1.0
    table = Table(title=f"{res.recording.meta.path.name}: predicted activity", title_justify="left")
    for col, just in (("activity", "left"), ("seconds", "right"), ("share", "right")):
        table.add_column(col, justify=just)  # type: ignore[arg-type]
    for name, sec in s.seconds.items():
        table.add_row(name, f"{sec:.1f}", f"{100 * sec / total:.1f}%")
    out.print(table)
    parts = []
    if s.unknown_no_window_s:
        parts.append(f"{s.unknown_no_window_s:.1f} s without a full model window (recording edges, next to gaps)")
    if s.unknown_missing_s:
        parts.append(f"{s.unknown_missing_s:.1f} s with a sensor value missing on the grid")
    if parts:
        out.print("unknown: " + "; ".join(parts), soft_wrap=True)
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
    online = _online(res)
    if online:
        out.print(
            f"online: per-step latency median {online['latency_median_us']:.0f} µs, p99 {online['latency_p99_us']:.0f} µs, "
            f"max {online['latency_max_us']:.0f} µs over {online['steps']} steps; "
            f"{'equal to' if res.batch_agrees else '[red]DIFFERENT from[/]'} the batch path "
            f"(max |Δp| {res.batch_max_diff:.1e})",
            soft_wrap=True,
        )


def _online(res: Any) -> dict | None:
    if not (res.online and res.latency_ns is not None and len(res.latency_ns)):
        return None
    import numpy as np

    lat = res.latency_ns / 1e3
    return {"steps": len(lat), "latency_median_us": float(np.median(lat)), "latency_p99_us": float(np.percentile(lat, 99)),
            "latency_max_us": float(lat.max()), "batch_agrees": bool(res.batch_agrees), "batch_max_diff": float(res.batch_max_diff)}


def _print_body_check(path: Path, devs: list, t0: int) -> None:
    """The physical cross-check's findings under the summary: where the body did other than
    commanded the classifier's labels can be wrong (it learnt commanded motion only)."""
    for d in devs:
        out.print(
            f"[bold red]body check:[/] {_seconds(d.start_ns, t0)}-{_seconds(d.end_ns, t0)} s: body "
            f"[bold]{d.observed}[/], commanded {d.commanded} ({d.kind}, from wheel odometry against the IMU)",
            soft_wrap=True,
        )
    out.print(f"the labels above are the classifier's alone; [bold]proprio-logs diff-control {path}[/] weighs both",
              highlight=False, soft_wrap=True)


def _label_one(rec: Path, target: Path, options: dict, force: bool, track: Any, as_json: bool, announce: Any) -> dict:
    """Label, write and report one recording; its JSON document."""
    from proprio_logs.analyze.control import label_checked
    from proprio_logs.analyze.label import summarize
    from proprio_logs.export.labelled import write_labelled
    from proprio_logs.export.tables import deviation_records
    from proprio_logs.ingest.formats import check_input

    check_input(rec)
    lc = label_checked(rec, progress=track.reading(rec.name), **options)
    res, check = lc.label, lc.check
    announce(res)
    warnings = [*res.warnings, *([lc.check_skipped] if lc.check_skipped else [])]
    for w in warnings:
        warn(f"{rec}: {w}")
    write_labelled(res, rec, target, check, force=force)
    wrote(target)
    s = summarize(res.predictions, res.frame)
    t0 = int(res.recording.meta.start_ns or res.predictions.t_ns[0])
    body = list(check.deviations) if check is not None and check.deviations else []
    if not as_json:
        _print_summary(res, s)
        if body:
            _print_body_check(rec, body, t0)
    doc = {"recording": str(rec), "output": str(target), "model": str(res.model_path), "profile": res.profile.name,
           **asdict(s), "online": _online(res), "body_check": deviation_records(body, recording=str(rec), t0_ns=t0),
           "warnings": warnings}
    return doc


@cli_errors
def label_command(
    recordings: RecordingsArg = None,
    model: ModelOpt = None,
    out_arg: Annotated[str | None, typer.Option("-o", "--output", help=OUTPUT_HELP)] = None,
    online: Annotated[bool, typer.Option("--online", help="Run the streaming path (synchroniser + causal model, step by step) and report per-step latency.")] = False,
    profile: ProfileOpt = None,
    force: ForceOpt = False,
    time_source: TimeSourceOpt = None,
    physical: Annotated[bool, typer.Option("--physical/--no-physical", help="Report where wheel odometry and the IMU show the body doing other than commanded (wheeled robots).")] = True,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    follow: Annotated[bool, typer.Option("--follow", help="The MCAP is still being written (a robot still recording): read it as it grows, like tail -f, until its writer closes it, --idle seconds without growth, or Ctrl-C; then label what arrived and write the outputs.")] = False,
    idle: Annotated[float | None, typer.Option("--idle", min=0.1, help="With --follow: stop after this many seconds without new data.")] = None,
    as_json: JsonOpt = False,
) -> None:
    """Label every grid step with the activity the body performed.

    --json prints, per recording, the time per activity, agreement, body check and output as one
    object (a list of them for several recordings; a failed one is {"recording", "error"}); with a
    dataset -o OUT/, the summary rows."""
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.export.labelled import check_label_targets
    from proprio_logs.fleet import expand_inputs
    from proprio_logs.ingest.follow import Follow

    paths = expand_inputs(recordings or [], from_list=from_list)
    ts = time_source.value if time_source else None
    if wants_dataset(out_arg, len(paths)):
        return label_dataset(paths, Path(str(out_arg)), model=model, profile=profile, online=online, time_source=ts,
                             physical=physical, workers=workers, ray=ray, force=force, as_json=as_json)
    no_dataset_options(workers, ray)
    if follow and len(paths) != 1:
        raise typer.BadParameter("--follow follows one recording; give one MCAP file.")
    targets = check_label_targets(paths, Path(out_arg) if out_arg else None, force=force)
    options = {"model": model, "online": online, "profile": profile, "time_source": ts, "physical": physical,
               "follow": Follow(idle) if follow else None}
    failed, docs = 0, []
    announced: set[Path] = set()

    def announce(res: Any) -> None:
        if res.model_path not in announced:
            how = "given" if model is not None else f"shipped default for profile {res.profile.name!r}"
            err.print(f"model: {res.model_path} ({how})", highlight=False, soft_wrap=True)
            announced.add(res.model_path)

    with progress_bar(len(paths), "labelling") as track:
        for rec, target in zip(paths, targets):
            try:
                docs.append(_label_one(rec, target, options, force, track, as_json, announce))
            except (ProprioLogsError, OSError) as e:  # OSError: unreadable file (permissions, device)
                failed += 1
                err.print(f"[bold red]error:[/] {rec}: {e}", highlight=False, soft_wrap=True)
                docs.append({"recording": str(rec), "error": str(e)})
            track.advance(rec.name)
    if as_json:
        emit_json(one_or_many(docs))
    if failed:
        if len(paths) > 1:
            err.print(f"{failed} of {len(paths)} recording(s) failed.")
        raise typer.Exit(EXIT_ERROR)


def register(app: typer.Typer) -> None:
    """Add ``label`` to ``app``."""
    app.command("label")(label_command)
