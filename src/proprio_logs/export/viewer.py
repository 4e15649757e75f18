"""Where a recording's Rerun data goes, with its blueprint: a ``.rrd`` file, the native viewer,
or the web viewer. What is logged is `proprio_logs.export.rerun`'s, how it is laid out
`proprio_logs.export.blueprint`'s; this module joins the two (so neither imports the other
back).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import rerun as rr

from proprio_logs._io import atomic_path, check_output
from proprio_logs.export.blueprint import blueprint
from proprio_logs.export.rerun import ViewerError, log_all, new_stream
from proprio_logs.types import Deviation, FusedFrame, Predictions, Recording


def save_rrd(
    path: Path,
    recording: Recording | None,
    frame: FusedFrame | None,
    predictions: Predictions | None = None,
    deviations: Sequence[Deviation] = (),
    *,
    force: bool = False,
) -> Path:
    """Write one ``.rrd`` (data + default blueprint) atomically; never over the input or, without
    ``force``, over an existing file. Returns ``path``."""
    path = Path(path)
    inputs = [Path(recording.meta.path)] if recording is not None else []
    check_output(path, inputs=inputs, force=force)
    with atomic_path(path) as tmp:
        rec = new_stream()
        rec.save(tmp, default_blueprint=blueprint(recording, frame, predictions, deviations))
        log_all(rec, recording, frame, predictions, deviations)
        rec.flush()
        rec.disconnect()
    return path


def has_display() -> bool:
    """Whether a native viewer window can open here (macOS/Windows, or an X11/Wayland display)."""
    import os
    import sys

    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def spawn_viewer(
    recording: Recording | None,
    frame: FusedFrame | None,
    predictions: Predictions | None = None,
    deviations: Sequence[Deviation] = (),
    *,
    port: int = 9876,
) -> None:
    """Start the native viewer (detached: it stays open after this process exits) and stream into it.

    A viewer already listening on ``port`` is reused. Raises `ViewerError` if none comes up.
    """
    import os
    import shutil
    import sys

    if shutil.which("rerun") is None:  # running from a venv that is not on PATH: use its viewer
        os.environ["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    rec = new_stream()
    rec.spawn(port=port, connect=False, detach_process=True)
    if not _listening(port):
        raise ViewerError(
            f"The Rerun viewer did not start (nothing listens on port {port}; it needs a display and a "
            "Vulkan/Metal/DX12 graphics driver). Use -o FILE.rrd, or --web for the browser viewer."
        )
    rec.connect_grpc(
        f"rerun+http://127.0.0.1:{port}/proxy", default_blueprint=blueprint(recording, frame, predictions, deviations)
    )
    log_all(rec, recording, frame, predictions, deviations)
    try:
        rec.flush(timeout_sec=60.0)
    except RuntimeError as err:
        raise ViewerError(f"Sending the recording to the Rerun viewer failed: {err}. Use -o FILE.rrd.") from err
    rec.disconnect()


def _listening(port: int, timeout_s: float = 2.0) -> bool:
    import socket
    import time

    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return True
        except OSError:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.1)


def serve_web(
    recording: Recording | None,
    frame: FusedFrame | None,
    predictions: Predictions | None = None,
    deviations: Sequence[Deviation] = (),
    *,
    web_port: int = 9090,
    grpc_port: int = 9876,
) -> tuple[rr.RecordingStream, str]:
    """Serve the recording to the web viewer on localhost; returns the stream (keep it alive:
    the servers stop with it and with this process) and the address to open in a browser."""
    from urllib.parse import quote

    rec = new_stream()
    uri = rec.serve_grpc(grpc_port=grpc_port, default_blueprint=blueprint(recording, frame, predictions, deviations))
    rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=uri)
    log_all(rec, recording, frame, predictions, deviations)
    rec.flush()
    return rec, f"http://localhost:{web_port}/?url={quote(uri, safe='')}"
