"""CLI: ``proprio-logs view`` — a recording, its labels and its deviations in the Rerun viewer."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.api import check_input, check_output, default_output, load_view, viewer
from proprio_logs.cli._common import QuietOpt, cli_errors, note, out, warn, warn_for
from proprio_logs.cli._fleet import check_model
from proprio_logs.cli._options import ForceOpt, JsonOpt, ModelOpt, ProfileOpt, emit_json, wrote
from proprio_logs.cli._outputs import check_suffix
from proprio_logs.cli._progress import progress_bar
from proprio_logs.errors import OutputError


def default_rrd(recording: Path) -> Path:
    """``<rec>.rrd`` beside the input (a rosbag2 folder ``run/`` gives ``run.rrd``): `default_output`."""
    return default_output(recording, ".rrd")


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("view", short_help="A recording, its labels and deviations in the Rerun viewer.")(view)


def _report(
    as_json: bool, recording: Path, how: str, parts: tuple, *, output: Path | None = None, url: str | None = None
) -> None:
    if as_json:
        _, _, pred, devs = parts
        emit_json(
            {
                "recording": str(recording),
                "viewer": how,
                "output": output,
                "url": url,
                "predictions": pred is not None,
                "deviations": len(devs),
            }
        )


@cli_errors
def view(
    recording: Annotated[Path, typer.Argument(metavar="REC", help="Recording: .mcap, .bag, or a rosbag2 folder.")],
    model: ModelOpt = None,
    output: Annotated[
        Path | None,
        typer.Option(
            "--output", "-o", metavar="OUT.rrd", dir_okay=False, help="Write an .rrd file instead of opening a viewer."
        ),
    ] = None,
    save: Annotated[
        Path | None, typer.Option("--save", dir_okay=False, hidden=True, help="Deprecated: -o/--output.")
    ] = None,
    web: Annotated[bool, typer.Option("--web", help="Serve the web viewer here and print its address.")] = False,
    no_labels: Annotated[
        bool, typer.Option("--no-labels", help="Sensors and heatmap only: no model, no predictions.")
    ] = False,
    profile: ProfileOpt = None,
    force: ForceOpt = False,
    web_port: Annotated[
        int, typer.Option("--web-port", metavar="PORT", help="HTTP port of the web viewer (with --web).")
    ] = 9090,
    grpc_port: Annotated[
        int, typer.Option("--grpc-port", metavar="PORT", help="Port the web viewer reads from (with --web).")
    ] = 9876,
    as_json: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Show a recording in Rerun: raw sensors, fused heatmap, commanded vs predicted activity, deviations.

    Opens the native viewer when a display is available; -o/--output writes an .rrd (the
    extension must be .rrd); --web serves the web viewer. Without a display and without an
    option it writes <recording>.rrd beside the input. --json prints what was shown or written
    as one JSON object (recording, viewer, output, url, predictions, deviations).
    """
    if save is not None:
        warn("--save is deprecated; use -o/--output.")
        output = output or save
    if output is not None and web:
        raise OutputError(
            "Options -o/--output and --web exclude each other; write the .rrd, then open it with 'rerun FILE.rrd'."
        )
    check_input(recording)
    check_model(model)
    if output is not None:
        check_suffix(output, (".rrd",), why="a Rerun recording")
    # Rerun's own log lines (coloured, several per failure) repeat what our one-line errors say;
    # RUST_LOG is read when rerun is imported, so it is set before.
    os.environ.setdefault("RUST_LOG", "off")
    rrx = viewer()

    if web:
        rrx.check_ports(web_port=web_port, grpc_port=grpc_port)

    target = output
    if target is None and not web and not rrx.has_display():
        target = default_rrd(recording)
        if target.exists() and not force:
            raise OutputError(
                f"No display here, so the view goes to {target}, which exists; pass --force to replace it, "
                "-o OTHER.rrd for another file, or --web to serve the web viewer."
            )
    if target is not None:
        check_output(target, inputs=[recording], force=force)

    with progress_bar(1, "viewing") as track:
        shown = load_view(
            recording, model=model, profile=profile, labels=not no_labels, progress=track.reading(recording.name)
        )
    for w in shown.warnings:
        warn_for(recording, w)
    parts = shown.layers()
    if target is not None:
        rrx.save_rrd(target, *parts, force=force)
        wrote(target)
        if output is None:
            note(
                f"No display found (DISPLAY/WAYLAND_DISPLAY unset): open it with 'rerun {target}' on a machine "
                f"with a display, or serve it here with 'proprio-logs view {recording} --web'."
            )
        return _report(as_json, recording, "file", parts, output=target)
    if web:
        stream, url = rrx.serve_web(*parts, web_port=web_port, grpc_port=grpc_port)
        if as_json:
            _report(as_json, recording, "web", parts, url=url)
        else:
            out.print(f"Web viewer: {url}", highlight=False, soft_wrap=True)
        note("Serving until Ctrl-C.")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            stream.disconnect()
        return
    try:
        rrx.spawn_viewer(*parts)
    except rrx.ViewerError as e:
        fallback = default_rrd(recording)
        if fallback.exists() and not force:
            raise
        warn(f"{e} Writing {fallback} instead.")
        rrx.save_rrd(fallback, *parts, force=force)
        wrote(fallback)
        return _report(as_json, recording, "file", parts, output=fallback)
    note(f"Opened {recording} in the Rerun viewer.")
    _report(as_json, recording, "native", parts)
