"""CLI: ``proprio-logs view`` — a recording, its labels and its deviations in the Rerun viewer."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.cli._common import cli_errors, err, out, progress_bar, warn


def default_rrd(recording: Path) -> Path:
    """``<rec>.rrd`` beside the input (a rosbag2 folder ``run/`` gives ``run.rrd``)."""
    recording = Path(recording)
    return recording.parent / (recording.name + ".rrd" if recording.is_dir() else recording.stem + ".rrd")


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("view")(view)


@cli_errors
def view(
    recording: Annotated[Path, typer.Argument(exists=True, help="Recording: .mcap, .bag, or a rosbag2 folder.")],
    model: Annotated[
        Path | None,
        typer.Option("--model", "-m", exists=True, dir_okay=False, help="ONNX model (default: the shipped one for the recording's profile)."),
    ] = None,
    save: Annotated[
        Path | None, typer.Option("--save", "-o", dir_okay=False, help="Write an .rrd file instead of opening a viewer.")
    ] = None,
    web: Annotated[bool, typer.Option("--web", help="Serve the web viewer on localhost and print its address.")] = False,
    no_labels: Annotated[bool, typer.Option("--no-labels", help="Sensors and heatmap only: no model, no predictions.")] = False,
    profile: Annotated[
        str | None, typer.Option("--profile", "-p", help="Robot profile name or TOML file (default: the one the model carries, else matched from the topics).")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing .rrd.")] = False,
    web_port: Annotated[int, typer.Option("--web-port", help="HTTP port of the web viewer (with --web).")] = 9090,
    grpc_port: Annotated[int, typer.Option("--grpc-port", help="Port the web viewer reads the data from (with --web).")] = 9876,
) -> None:
    """Show a recording in Rerun: raw sensors, fused heatmap, commanded vs predicted activity, deviations.

    Opens the native viewer when a display is available; --save writes an .rrd; --web serves the
    web viewer. Without a display and without an option it saves <recording>.rrd beside the input.
    """
    from proprio_logs._io import check_output
    from proprio_logs.errors import OutputError

    if save is not None and web:
        raise OutputError("Options --save and --web exclude each other; save the .rrd, then open it with 'rerun FILE.rrd'.")
    from proprio_logs.export import rerun as rrx

    target = save
    if target is None and not web and not rrx.has_display():
        target = default_rrd(recording)
        if target.exists() and not force:
            raise OutputError(
                f"No display here, so the view goes to {target}, which exists; pass --force to replace it, "
                "--save OTHER.rrd for another file, or --web to serve the web viewer."
            )
    if target is not None:
        check_output(target, inputs=[recording], force=force)

    parts = _load(recording, model=model, profile=profile, no_labels=no_labels)
    rec, frame, pred, devs = parts
    if target is not None:
        rrx.save_rrd(target, rec, frame, pred, devs, force=force)
        out.print(f"Saved {target}")
        if save is None:
            err.print(
                f"No display found (DISPLAY/WAYLAND_DISPLAY unset): open it with 'rerun {target}' on a machine "
                f"with a display, or serve it here with 'proprio-logs view {recording} --web'.",
                highlight=False,
                soft_wrap=True,
            )
        return
    if web:
        import time

        stream, url = rrx.serve_web(rec, frame, pred, devs, web_port=web_port, grpc_port=grpc_port)
        out.print(f"Web viewer: {url}", highlight=False, soft_wrap=True)
        err.print("Serving until Ctrl-C.")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            stream.disconnect()
        return
    try:
        rrx.spawn_viewer(rec, frame, pred, devs)
    except rrx.ViewerError as e:
        fallback = default_rrd(recording)
        if fallback.exists() and not force:
            raise
        warn(f"{e} Saving {fallback} instead.")
        rrx.save_rrd(fallback, rec, frame, pred, devs, force=force)
        out.print(f"Saved {fallback}")
        return
    out.print(f"Opened {recording} in the Rerun viewer.")


def _load(recording: Path, *, model: Path | None, profile: str | None, no_labels: bool):  # type: ignore[no-untyped-def]
    """(Recording, FusedFrame, Predictions | None, deviations) of a file; says why labels are missing.

    Deviations are those of ``diff-control`` (classifier and physical cross-check merged).
    """
    from proprio_logs.errors import ModelError

    result = None
    if not no_labels:
        from proprio_logs.analyze.control import diff_control

        try:
            with progress_bar(1, "viewing") as track:
                result = diff_control(recording, model=model, profile=profile, progress=track.reading(recording.name))
        except ModelError as e:
            if model is not None:
                raise
            warn(f"showing sensors and heatmap only: {e}")
    if result is None:
        from proprio_logs.analyze.label import recording_profile
        from proprio_logs.fusion import fuse
        from proprio_logs.ingest import open_recording
        from proprio_logs.profiles import load_profile

        if model is not None:
            from proprio_logs.learn.inference import open_model

            prof = open_model(model, profile).profile
        else:
            prof = load_profile(profile) if profile is not None else recording_profile(recording)
        with progress_bar(1, "viewing") as track:
            rec = open_recording(recording, prof, progress=track.reading(recording.name))
        for w in rec.meta.warnings:
            warn(w)
        frame = fuse(rec, prof)
        for w in frame.warnings:
            warn(w)
        return rec, frame, None, []
    label = result.label
    for w in label.warnings:
        warn(w)
    pred = label.predictions
    if pred.commanded is None or not any(c is not None for c in pred.commanded):
        warn(f"{recording} has no commanded activity (annotations): showing predictions only, no deviations.")
        return label.recording, label.frame, pred, []
    return label.recording, label.frame, pred, list(result.deviations)
