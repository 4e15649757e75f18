"""CLI: ``proprio-logs info REC...`` (topics, rates, gaps, annotations, matching profile)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from proprio_logs.api import TimeSource, recording_summary
from proprio_logs.cli._common import (
    QuietOpt,
    cli_errors,
    exit_if_failed,
    failure,
    out,
    plural,
    printable,
    safe_text,
    warn,
)
from proprio_logs.cli._options import JsonOpt, MatchedProfileOpt, emit_json, one_or_many
from proprio_logs.errors import ProprioLogsError


@cli_errors
def info_command(
    recordings: Annotated[
        list[Path], typer.Argument(metavar="REC", help="Recordings (.mcap, .bag, rosbag2 folder, .db3).")
    ],
    as_json: JsonOpt = False,
    profile: MatchedProfileOpt = None,
    time_source: Annotated[
        TimeSource | None,
        typer.Option("--time-source", help="The clock of rates and gaps (default: the one fusion reads)."),
    ] = None,
    quiet: QuietOpt = False,
) -> None:
    """Per topic: type, encoding, count, rate, largest gap; annotations; profile; warnings.

    Rates and gaps are measured on the clock fusion uses (the profile's, normally the header
    stamps, log time where a message has none), or --time-source; the clock column says which.
    Annotations: the time per label of the profile's annotation topic; other text topics are
    counted. Names from the recording are shown as they are, their markup and terminal control
    sequences escaped (`safe_text`). --json prints the summary object of the recording (a list
    of them for several; a recording that failed is {"recording", "error"})."""
    docs, failed = [], 0
    for path in recordings:
        try:
            s = recording_summary(path, profile, time_source=time_source.value if time_source else None)
        except (ProprioLogsError, OSError) as e:  # the others are still shown
            failed += 1
            docs.append(failure(e, path))
            continue
        docs.append(s)  # its warnings are in it
        if not as_json:
            _print(s)
    if as_json:
        emit_json(one_or_many(docs))
    exit_if_failed(failed, len(recordings), "are shown")


MAX_LABELS = 20
"""Annotation labels shown (of more, the longest); the rest are counted in one row."""


def _print(s: dict) -> None:
    out.print(
        f"[bold]{safe_text(s['path'])}[/]  format: {s['format']}, duration: {s['duration_s']:.3f} s, "
        f"profile: {s['profile'] or 'none'}, times: {s['time_source']}",
        highlight=False,
        soft_wrap=True,
    )
    table = Table()
    for col in ("topic", "type", "encoding", "count", "rate Hz", "max gap s", "clock"):
        table.add_column(col, justify="right" if col in ("count", "rate Hz", "max gap s") else "left", overflow="fold")
    for t in s["topics"]:
        gap = "" if t["max_gap_s"] is None else f"{t['max_gap_s']:.3f}"
        names = (Text(printable(t[k])) for k in ("topic", "type", "encoding"))
        table.add_row(*names, str(t["count"]), f"{t['rate_hz']:.2f}", gap, t["clock"])
    out.print(table)
    for t in s["topics"]:
        if "joints" in t:
            joints = ", ".join(map(safe_text, t["joints"])) or "(no names)"
            out.print(f"{safe_text(t['topic'])}: joints {joints}", highlight=False, soft_wrap=True)
        if "imu_fields" in t:
            absent = [f for f in ("angular_velocity", "linear_acceleration", "orientation") if f not in t["imu_fields"]]
            out.print(
                f"{safe_text(t['topic'])}: fills {', '.join(t['imu_fields']) or 'nothing'}"
                + (f" (no {', '.join(absent)})" if absent else ""),
                highlight=False,
                soft_wrap=True,
            )
    if s["annotations"]:
        out.print(Text(f"annotations on {printable(s['annotation_topic'])}:"), soft_wrap=True)  # a title would wrap
        ann = Table()
        ann.add_column("label")
        ann.add_column("total s", justify="right")
        labels = list(s["annotations"].items())
        if len(labels) > MAX_LABELS:
            labels.sort(key=lambda kv: -kv[1])
        for label, secs in labels[:MAX_LABELS]:
            ann.add_row(Text(printable(label)), f"{secs:.2f}")
        if len(labels) > MAX_LABELS:
            rest = labels[MAX_LABELS:]
            ann.add_row(f"({plural(len(rest), 'more label')})", f"{sum(v for _, v in rest):.2f}")
        out.print(ann)
    for w in s["warnings"]:
        warn(w)


def register(app: typer.Typer) -> None:
    """Add ``info`` to app."""
    app.command("info", short_help="Topics, rates, gaps, annotations and profile of recordings.")(info_command)
