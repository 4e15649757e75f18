"""``label --segments``: each annotated segment labelled as a whole by a segment model. Thin: parse,
call `proprio_logs.api.label_segments_file`, write the ``.segments`` table, print."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, err, error_line, error_text, out, warn
from proprio_logs.cli._options import emit_json, one_or_many, wrote

SegmentsOpt = Annotated[
    bool,
    typer.Option(
        "--segments",
        help="Label each annotated segment as a whole with a segment model (-m, trained with train --kind lda-prefix or "
        "another segment kind): its predicted and annotated class and after how many readings the decision held. "
        "Writes <rec>.segments.parquet (or -o .parquet/.csv) instead of the per-step labels.",
    ),
]


def print_segments(report: Any) -> None:
    """One row per segment, then the accuracy over the segments annotated with a model class."""
    from rich.table import Table

    table = Table(title=f"{report.recording.name}: segments by {report.model_path.name}", title_justify="left")
    for col, just in (
        ("#", "right"),
        ("start s", "right"),
        ("end s", "right"),
        ("annotated", "left"),
        ("predicted", "left"),
        ("p", "right"),
        ("stable from", "right"),
        ("of", "right"),
    ):
        table.add_column(col, justify=just)  # type: ignore[arg-type]
    for r in report.records():
        mark = "" if r["correct"] else "[red]"
        table.add_row(
            str(r["segment"]),
            f"{r['start_s']:.1f}",
            f"{r['end_s']:.1f}",
            r["annotated"],
            f"{mark}{r['predicted']}",
            f"{r['confidence']:.2f}",
            f"{r['stable_from']} ({r['stable_s']:.1f} s)",
            str(r["readings"]),
        )
    out.print(table)
    s = report.summary()
    if s["accuracy"] is not None:
        out.print(
            f"segments right: [bold]{100 * s['accuracy']:.1f}%[/] of {s['scored']} annotated with a class of the "
            f"model; decision held from reading {s['median_stable_from']:g} on (median)",
            soft_wrap=True,
        )
    elif not s["n_segments"]:
        out.print("no annotated segment (other than standing) to label")


def label_segments_command(
    paths: list[Path],
    *,
    model: Path | None,
    out_arg: str | None,
    profile: str | None,
    time_source: str | None,
    force: bool,
    as_json: bool,
) -> None:
    """``label --segments`` over ``paths`` (one output each, as ``label``'s)."""
    from proprio_logs._io import output_targets
    from proprio_logs.analyze.segments import SEGMENTS_SUFFIX
    from proprio_logs.api import label_segments_file
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.export.tables import TABLE_SUFFIXES, write_table
    from proprio_logs.ingest.formats import check_input

    if model is None:
        raise typer.BadParameter(
            "--segments needs -m, a segment model: train one with 'proprio-logs train REC... --profile P "
            "--kind lda-prefix -o seg.onnx' (no segment model ships with proprio-logs)."
        )
    output = Path(out_arg) if out_arg else None
    if output is not None and not output.is_dir() and output.suffix.lower() not in TABLE_SUFFIXES:
        raise typer.BadParameter(
            f"--segments writes a table: -o must end in .parquet or .csv (or be a folder), got {output}."
        )
    targets = output_targets(paths, output, SEGMENTS_SUFFIX, force=force)
    docs, failed = [], 0
    for rec, target in zip(paths, targets):
        try:
            check_input(rec)
            report = label_segments_file(rec, model, profile=profile, time_source=time_source)
            for w in report.warnings:
                warn(f"{rec}: {w}")
            meta = {"proprio_logs.segments": json.dumps({"model": str(model), "classes": list(report.classes)})}
            write_table(report.table(), target, metadata=meta)
            wrote(target, f": {len(report.labels)} segments")
            if not as_json:
                print_segments(report)
            docs.append(
                {
                    "recording": str(rec),
                    "output": str(target),
                    "model": str(model),
                    "profile": report.profile.name,
                    **report.summary(),
                    "segments": report.records(),
                    "warnings": list(report.warnings),
                }
            )
        except (ProprioLogsError, OSError) as e:
            failed += 1
            err.print(f"[bold red]error:[/] {rec}: {error_line(e)}", highlight=False, soft_wrap=True)
            docs.append({"recording": str(rec), "error": error_text(e)})
    if as_json:
        emit_json(one_or_many(docs))
    if failed:
        raise typer.Exit(EXIT_ERROR)
