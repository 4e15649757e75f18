"""CLI: ``proprio-logs fuse`` (recordings -> fused, labelled Parquet frames)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.cli._common import cli_errors, err, out, warn
from proprio_logs.cli._options import ForceOpt, JsonOpt, TimeSourceOpt, emit_json, wrote
from proprio_logs.limits import MAX_GAP_FACTOR, MAX_RATE_HZ, MAX_SECONDS, MIN_RATE_HZ


def _profile_for(path: Path, profile: str | None):  # noqa: ANN202 (Profile, imported lazily)
    from proprio_logs.api import recording_profile
    from proprio_logs.profiles import load_profile

    return load_profile(profile) if profile is not None else recording_profile(path)


def _outputs(recordings: list[Path], output: Path | None, one_file: bool, force: bool) -> list[Path]:
    """``--one-file``: ``output`` alone; else one output per recording by the naming rule
    label, diff-control and view use (`proprio_logs._io.output_targets`, ``<rec>.parquet``,
    beside each recording without ``output``)."""
    from proprio_logs._io import check_output, output_targets
    from proprio_logs.errors import OutputError

    if one_file:
        if output is None:
            raise OutputError("--one-file writes one file: name it with -o OUT.parquet.", param="output")
        return [check_output(output, inputs=recordings, force=force)]
    try:
        return output_targets(recordings, output, ".parquet", force=force)
    except OutputError as e:
        if output is not None and len(recordings) > 1 and not output.is_dir():
            raise OutputError(
                f"{e} Or pass --one-file to write {output} with a 'recording' column.", param=e.param
            ) from e
        raise


def fuse_command(
    recordings: Annotated[list[Path], typer.Argument(help="Recordings (.mcap, .bag, rosbag2 folder).")],
    output: Annotated[
        Path | None,
        typer.Option(
            "-o",
            "--output",
            help="Output .parquet, or a folder: <rec>.parquet in it per recording (as label names its outputs); "
            "default: <rec>.parquet beside each recording.",
        ),
    ] = None,
    profile: Annotated[
        str | None, typer.Option("--profile", "-p", help="Profile name or .toml (default: the matching shipped one).")
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option(
            "--rate",
            help="Grid rate in Hz, at most 1000 (default: the profile's).",
            min=MIN_RATE_HZ,
            max=MAX_RATE_HZ,
        ),
    ] = None,
    max_gap_factor: Annotated[
        float | None,
        typer.Option(
            "--max-gap-factor",
            help="Gap limit in median sensor periods (default: the profile's).",
            min=0.001,
            max=MAX_GAP_FACTOR,
        ),
    ] = None,
    trim: Annotated[
        float | None,
        typer.Option(
            "--trim",
            help="Seconds around a label change marked near_transition (default: the profile's).",
            min=0.0,
            max=MAX_SECONDS,
        ),
    ] = None,
    one_file: Annotated[
        bool, typer.Option("--one-file", help="Write all recordings into one file with a 'recording' column.")
    ] = False,
    force: ForceOpt = False,
    time_source: TimeSourceOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Fuse recordings onto one equidistant grid: scaled attributes, valid flag, commanded label.

    --json prints {"outputs": [...], "recordings": [{recording, output, rows, valid, span_s, lag_s, warnings}]}."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from proprio_logs.fusion import fuse, write_frame, write_frames
    from proprio_logs.ingest import open_recording
    from proprio_logs.ingest.formats import check_input

    for path in recordings:
        check_input(path)
    targets = _outputs(recordings, output, one_file, force)
    frames, docs = [], []
    table = Table("recording", "rows", "valid", "span s", "lag s", "warnings")
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=True,
        disable=len(recordings) < 2,
    ) as progress:
        task = progress.add_task("fusing", total=len(recordings))
        for k, path in enumerate(recordings):
            progress.update(task, description=f"fusing {path.name}")
            prof = _profile_for(path, profile)
            rec = open_recording(path, prof, time_source=time_source)
            frame = fuse(rec, prof, rate_hz=rate, max_gap_factor=max_gap_factor, trim_s=trim)
            for w in (*rec.meta.warnings, *frame.warnings):
                warn(f"{path.name}: {w}")
            if not one_file:
                write_frame(frame, targets[k])
            else:
                frames.append(frame)
            n = len(frame)
            span = (frame.t_ns[-1] - frame.t_ns[0]) / 1e9 if n else 0.0
            table.add_row(
                path.name,
                str(n),
                f"{100 * frame.valid.mean():.1f}%",
                f"{span:.1f}",
                "-" if frame.lag_s is None else f"{frame.lag_s:.3f}",
                str(len(frame.warnings)),
            )
            docs.append(
                {
                    "recording": str(path),
                    "output": str(targets[0 if one_file else k]),
                    "rows": n,
                    "valid": float(frame.valid.mean()) if n else 0.0,
                    "span_s": float(span),
                    "lag_s": frame.lag_s,
                    "warnings": [*rec.meta.warnings, *frame.warnings],
                }
            )
            progress.advance(task)
    if one_file:
        write_frames(frames, targets[0])
    wrote(", ".join(str(t) for t in targets))
    if as_json:
        emit_json({"outputs": [str(t) for t in targets], "recordings": docs})
    else:
        out.print(table)


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("fuse")(cli_errors(fuse_command))
