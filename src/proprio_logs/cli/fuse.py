"""CLI: ``proprio-logs fuse`` (recordings -> fused, labelled Parquet frames)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from proprio_logs.api import (
    MAX_GAP_FACTOR,
    MAX_RATE_HZ,
    MAX_SECONDS,
    MIN_RATE_HZ,
    check_input,
    check_output,
    fuse,
    load_profile,
    open_recording,
    output_targets,
    write_frame,
    write_frames,
)
from proprio_logs.cli._common import QuietOpt, cli_errors, exit_if_failed, failure, out, printable, warn_for
from proprio_logs.cli._options import ForceOpt, JsonOpt, MatchedProfileOpt, TimeSourceOpt, emit_json, wrote
from proprio_logs.cli._outputs import check_suffix, make_folder, wants_folder
from proprio_logs.cli._progress import progress_bar
from proprio_logs.errors import OutputError, ProprioLogsError


def _outputs(recordings: list[Path], out_arg: str | None, one_file: bool, force: bool) -> list[Path]:
    """``--one-file``: ``-o`` alone; a folder (`wants_folder`, made if missing): ``<rec>.parquet``
    in it per recording; else ``-o`` one ``.parquet``, or ``<rec>.parquet`` beside each recording
    (`proprio_logs._io.output_targets`, the naming label uses). Checked before any work."""
    if one_file:
        if out_arg is None:
            raise OutputError("--one-file writes one file: name it with -o OUT.parquet.", param="output")
        return [check_output(check_suffix(out_arg, (".parquet",)), inputs=recordings, force=force)]
    if wants_folder(out_arg, len(recordings), instead="pass --one-file to write one file with a 'recording' column"):
        return output_targets(recordings, make_folder(str(out_arg)), ".parquet", force=force)
    if out_arg is not None:
        check_suffix(out_arg, (".parquet", "a folder (ending in '/')"), why="a fused frame is Parquet")
    return output_targets(recordings, Path(out_arg) if out_arg else None, ".parquet", force=force)


def fuse_command(
    recordings: Annotated[list[Path], typer.Argument(metavar="REC", help="Recordings (.mcap, .bag, rosbag2 folder).")],
    output: Annotated[
        str | None, typer.Option("-o", "--output", metavar="PATH", help="Output .parquet or folder (see above).")
    ] = None,
    profile: MatchedProfileOpt = None,
    rate: Annotated[
        float | None,
        typer.Option(
            "--rate", metavar="HZ", help="Grid rate (default: the profile's).", min=MIN_RATE_HZ, max=MAX_RATE_HZ
        ),
    ] = None,
    max_gap_factor: Annotated[
        float | None,
        typer.Option(
            "--max-gap-factor",
            metavar="X",
            help="Gap limit in median sensor periods (default: the profile's).",
            min=0.001,
            max=MAX_GAP_FACTOR,
        ),
    ] = None,
    trim: Annotated[
        float | None,
        typer.Option(
            "--trim",
            metavar="SECONDS",
            help="Near a label change: near_transition (default: the profile's).",
            min=0.0,
            max=MAX_SECONDS,
        ),
    ] = None,
    one_file: Annotated[bool, typer.Option("--one-file", help="All recordings in one -o file (see above).")] = False,
    force: ForceOpt = False,
    time_source: TimeSourceOpt = None,
    as_json: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Fuse recordings onto one equidistant grid: scaled attributes, valid flag, commanded label.

    Each recording gives <rec>.parquet beside it, or in the folder -o names (a path ending in
    '/', an existing folder, or with several inputs; made if missing), or -o one .parquet file
    (a fused frame is Parquet: its metadata travels with it; columns: docs/outputs.md).
    --one-file -o OUT.parquet writes all recordings into one file with a 'recording' column. A
    recording that fails is reported and the others are written (exit status 2). --json prints
    {"outputs": [...], "recordings": [{recording, output, rows, valid, span_s, lag_s,
    warnings}]}, a failed recording as {"recording", "error"}."""
    prof = load_profile(profile) if profile is not None else None  # a bad --profile: one error, before any work
    targets = _outputs(recordings, output, one_file, force)
    frames, docs, failed = [], [], 0
    table = Table("recording", "rows", "valid", "span s", "lag s", "warnings")
    with progress_bar(len(recordings), "fusing") as track:
        for k, path in enumerate(recordings):
            target = targets[0 if one_file else k]
            try:
                frame, doc = _fuse_one(path, prof, target, track, time_source, rate, max_gap_factor, trim, one_file)
            except (ProprioLogsError, OSError) as e:
                failed += 1
                docs.append(failure(e, path))
            else:
                frames.append(frame)
                docs.append(doc)
                table.add_row(*_row(path, doc))
            track.advance(path.name)
    written = list(dict.fromkeys(d["output"] for d in docs if "error" not in d))
    if one_file and frames:
        write_frames(frames, targets[0])
    if written:
        wrote(", ".join(written))
    if as_json:
        emit_json({"outputs": written, "recordings": docs})
    elif frames:
        out.print(table)
    exit_if_failed(failed, len(recordings), "were written")


def _fuse_one(
    path: Path, prof: Any, target: Path, track: Any, time_source: Any, rate: Any, gap: Any, trim: Any, keep: bool
) -> tuple[Any, dict]:
    """Fuse one recording (written to ``target`` unless ``keep``: the one file takes it later)."""
    check_input(path)
    rec = open_recording(path, prof, time_source=time_source, progress=track.reading(path.name), extras=False)
    frame = fuse(rec, rate_hz=rate, max_gap_factor=gap, trim_s=trim)
    warnings = [*rec.meta.warnings, *frame.warnings]
    for w in warnings:
        warn_for(path, w)
    if not keep:
        write_frame(frame, target)
    n = len(frame)
    span = (frame.t_ns[-1] - frame.t_ns[0]) / 1e9 if n else 0.0
    return frame, {
        "recording": str(path),
        "output": str(target),
        "rows": n,
        "valid": float(frame.valid.mean()) if n else 0.0,
        "span_s": float(span),
        "lag_s": frame.lag_s,
        "warnings": warnings,
    }


def _row(path: Path, d: dict) -> tuple[str, ...]:
    lag = "-" if d["lag_s"] is None else f"{d['lag_s']:.3f}"
    return (
        printable(path.name),
        str(d["rows"]),
        f"{100 * d['valid']:.1f}%",
        f"{d['span_s']:.1f}",
        lag,
        str(len(d["warnings"])),
    )


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("fuse", short_help="Recordings fused onto one time grid, as Parquet.")(cli_errors(fuse_command))
