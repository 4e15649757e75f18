"""CLI: ``proprio-logs label`` (what the body did, per step). Thin: parse, call
`proprio_logs.api.label_file`, write, print with rich (or ``--json``)."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, cli_errors, err, error_line, error_text, safe_text, warn
from proprio_logs.cli._fleet import FromListOpt, RayOpt, WorkersOpt, label_dataset, no_dataset_options, wants_dataset
from proprio_logs.cli._label_options import FollowOpt, IdleOpt, LabelOutputOpt, OnlineOpt, PhysicalOpt
from proprio_logs.cli._label_report import print_body_check, print_summary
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
from proprio_logs.cli._segments import SegmentsOpt, label_segments_command


def _label_one(rec: Path, target: Path, options: dict, force: bool, track: Any, as_json: bool, announce: Any) -> dict:
    """Label, write and report one recording; its JSON document."""
    from proprio_logs.analyze.label import summarize
    from proprio_logs.api import label_file
    from proprio_logs.export.labelled import write_labelled
    from proprio_logs.export.tables import deviation_records
    from proprio_logs.ingest.formats import check_input

    check_input(rec)
    lc = label_file(rec, progress=track.reading(rec.name), **options)
    res, check = lc.label, lc.check
    announce(res)
    warnings = [*res.warnings, *([lc.check_skipped] if lc.check_skipped else [])]
    for w in warnings:
        warn(f"{rec}: {w}")
    write_labelled(res, rec, target, lc.deviations(), force=force)
    wrote(target)
    s = summarize(res.predictions, res.frame)
    t0 = int(res.recording.meta.start_ns or res.predictions.t_ns[0])
    body = list(check.deviations) if check is not None and check.deviations else []
    if not as_json:
        print_summary(res, s)
        if body:
            print_body_check(rec, body, t0)
    doc = {
        "recording": str(rec),
        "output": str(target),
        "model": str(res.model_path),
        "profile": res.profile.name,
        **asdict(s),
        "online": res.online_stats(),
        "body_check": deviation_records(body, recording=str(rec), t0_ns=t0),
        "warnings": warnings,
    }
    return doc


@cli_errors
def label_command(
    recordings: RecordingsArg = None,
    model: ModelOpt = None,
    out_arg: LabelOutputOpt = None,
    online: OnlineOpt = False,
    profile: ProfileOpt = None,
    force: ForceOpt = False,
    time_source: TimeSourceOpt = None,
    physical: PhysicalOpt = True,
    from_list: FromListOpt = None,
    workers: WorkersOpt = None,
    ray: RayOpt = None,
    follow: FollowOpt = False,
    idle: IdleOpt = None,
    segments: SegmentsOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Label every grid step with the activity the body performed.

    --json prints, per recording, the time per activity, agreement, body check and output as one
    object (a list of them for several recordings; a failed one is {"recording", "error"}); with a
    dataset -o OUT/, the summary rows; with --segments, the segments (class, annotation, stable from)."""
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.export.labelled import check_label_targets
    from proprio_logs.fleet import expand_inputs
    from proprio_logs.ingest.follow import Follow

    paths = expand_inputs(recordings or [], from_list=from_list)
    ts = time_source.value if time_source else None
    if segments:
        no_dataset_options(workers, ray)
        if online or follow:
            raise typer.BadParameter(
                "--segments labels the annotated segments of a whole recording; drop --online/--follow."
            )
        return label_segments_command(
            paths, model=model, out_arg=out_arg, profile=profile, time_source=ts, force=force, as_json=as_json
        )
    if wants_dataset(out_arg, len(paths)):
        return label_dataset(
            paths,
            Path(str(out_arg)),
            model=model,
            profile=profile,
            online=online,
            time_source=ts,
            physical=physical,
            workers=workers,
            ray=ray,
            force=force,
            as_json=as_json,
        )
    no_dataset_options(workers, ray)
    if follow and len(paths) != 1:
        raise typer.BadParameter("--follow follows one recording; give one MCAP file.")
    targets = check_label_targets(paths, Path(out_arg) if out_arg else None, force=force)
    options = {
        "model": model,
        "online": online,
        "profile": profile,
        "time_source": ts,
        "physical": physical,
        "follow": Follow(idle) if follow else None,
    }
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
                err.print(f"[bold red]error:[/] {safe_text(rec)}: {error_line(e)}", highlight=False, soft_wrap=True)
                docs.append({"recording": str(rec), "error": error_text(e)})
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
