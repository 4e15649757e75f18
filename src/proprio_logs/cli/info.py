"""CLI: ``proprio-logs info REC...`` (topics, rates, gaps, annotations, matching profile)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.cli._common import cli_errors, out, printable, safe_text, warn
from proprio_logs.cli._options import emit_json, one_or_many
from proprio_logs.types import TimeSource


@cli_errors
def info_command(
    recordings: Annotated[list[Path], typer.Argument(help="Recordings (.mcap, .bag, rosbag2 folder, .db3).")],
    as_json: Annotated[
        bool,
        typer.Option(
            "--json",
            help="Print one JSON document on stdout: the summary object of the recording (a list of them for several).",
        ),
    ] = False,
    profile: Annotated[
        str | None, typer.Option("--profile", "-p", help="Profile name or .toml (default: the matching shipped one).")
    ] = None,
    time_source: Annotated[
        TimeSource | None,
        typer.Option(
            "--time-source",
            help="Measure rates and gaps on the header stamps (log time where a message has none), the log time or the publish time; default: the profile's, as fusion reads it (normally header).",
        ),
    ] = None,
) -> None:
    """Per topic: type, encoding, count, duration, rate, largest gap (on the clock fusion uses, or
    --time-source; the clock column says which); annotations; profile; warnings.

    Names from the recording (topics, types, encodings, joints, labels) and its file name are
    shown as they are: markup and terminal control sequences in them are escaped (`safe_text`)."""
    from rich.table import Table
    from rich.text import Text

    from proprio_logs.ingest.summary import summarize

    docs = []
    for path in recordings:
        s = summarize(path, profile, time_source=time_source.value if time_source else None)
        if as_json:
            docs.append(s)  # its warnings are in it
            continue
        out.print(
            f"[bold]{safe_text(s['path'])}[/]  format: {s['format']}, duration: {s['duration_s']:.3f} s, "
            f"profile: {s['profile'] or 'none'}, times: {s['time_source']}",
            highlight=False,
            soft_wrap=True,
        )
        table = Table()
        for col in ("topic", "type", "encoding", "count", "rate Hz", "max gap s", "clock"):
            table.add_column(
                col, justify="right" if col in ("count", "rate Hz", "max gap s") else "left", overflow="fold"
            )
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
                absent = [
                    f for f in ("angular_velocity", "linear_acceleration", "orientation") if f not in t["imu_fields"]
                ]
                out.print(
                    f"{safe_text(t['topic'])}: fills {', '.join(t['imu_fields']) or 'nothing'}"
                    + (f" (no {', '.join(absent)})" if absent else ""),
                    highlight=False,
                    soft_wrap=True,
                )
        if s["annotations"]:
            ann = Table(title=Text(f"annotations on {printable(s['annotation_topic'])}"))
            ann.add_column("label")
            ann.add_column("total s", justify="right")
            for label, secs in s["annotations"].items():
                ann.add_row(Text(printable(label)), f"{secs:.2f}")
            out.print(ann)
        for w in s["warnings"]:
            warn(w)
    if as_json:
        emit_json(one_or_many(docs))


def register(app: typer.Typer) -> None:
    """Add ``info`` to app."""
    app.command("info")(info_command)
