"""Where a recording's Rerun data goes, with its blueprint: a ``.rrd`` file, the native viewer,
or the web viewer. What is logged is `proprio_logs.export.rerun`'s, how it is laid out
`proprio_logs.export.blueprint`'s; this module joins the two (so neither imports the other
back).
"""

from __future__ import annotations

import errno
import os
import shutil
import socket
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from urllib.parse import quote

import rerun as rr

from proprio_logs._io import atomic_path, check_output, write_error
from proprio_logs.errors import OutputError, ResourceError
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
    ``force``, over an existing file. Returns ``path``. `OutputError` if the file cannot be
    written (Rerun's file writer stops on a full disk: the error says so, no half file is left)."""
    path = Path(path)
    inputs = [Path(recording.meta.path)] if recording is not None else []
    check_output(path, inputs=inputs, force=force, folder=False)
    with atomic_path(path) as tmp:
        rec = new_stream()
        rec.save(tmp, default_blueprint=blueprint(recording, frame, predictions, deviations))
        log_all(rec, recording, frame, predictions, deviations)
        try:
            rec.flush(timeout_sec=_FLUSH_TIMEOUT_S)
        except RuntimeError as err:
            raise _rrd_error(path, tmp, err) from err
        finally:
            rec.disconnect()
    return path


_FLUSH_TIMEOUT_S = 600.0
"""Longest wait for Rerun's file writer (an hour's .rrd takes about a second): without a bound, a
writer that died on a full disk was once waited for forever."""


def _rrd_error(path: Path, tmp: Path, err: RuntimeError) -> OutputError:
    """Rerun's writer thread says only that it stopped (its reason goes to its log): a disk with
    almost nothing left is the usual one."""
    if shutil.disk_usage(tmp.parent).free < 1 << 20:
        return write_error(path, errno.ENOSPC)
    return OutputError(f"Cannot write {path}: Rerun's file writer stopped ({err}).", param="output")


def has_display() -> bool:
    """Whether a native viewer window can open here (macOS/Windows, or an X11/Wayland display)."""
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
    the servers stop with it and with this process) and the address to open in a browser.
    `ResourceError` naming the port (``web_port``, ``grpc_port``) that cannot be listened on."""
    check_ports(web_port=web_port, grpc_port=grpc_port)
    rec = new_stream()
    try:
        uri = rec.serve_grpc(
            grpc_port=grpc_port, default_blueprint=blueprint(recording, frame, predictions, deviations)
        )
        rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=uri)
        log_all(rec, recording, frame, predictions, deviations)
        rec.flush()
    except RuntimeError as err:  # taken since check_ports: rerun says only "Address already in use"
        text = str(err)
        grpc = "grpc" in text.lower() or f":{grpc_port})" in text
        param, port = ("grpc_port", grpc_port) if grpc else ("web_port", web_port)
        raise ResourceError(f"{param} {port} could not be served ({err}); choose another port.", param=param) from err
    return rec, f"http://localhost:{web_port}/?url={quote(uri, safe='')}"


def check_ports(**ports: int) -> None:
    """`ResourceError` unless every TCP port can be listened on here, on every address as Rerun's
    servers do; each named by its parameter (``web_port=9090``), which the CLI says as its flag.
    Checked before any work, so a busy port costs nothing."""
    seen: dict[int, str] = {}
    for param, port in ports.items():
        if not 1 <= port <= 65535:
            raise ResourceError(f"{param} must be a port number from 1 to 65535, got {port}.", param=param)
        if port in seen:
            raise ResourceError(f"{param} {port} is another server's port too; each needs its own.", param=param)
        seen[port] = param
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as a server does: TIME_WAIT is no use
            try:
                s.bind(("0.0.0.0", port))
            except OSError as e:
                if e.errno == errno.EADDRINUSE:
                    why = "is in use by another program (another viewer?)"
                elif e.errno == errno.EACCES:
                    why = "needs privileges this user does not have (ports below 1024)"
                else:
                    why = f"cannot be listened on ({e.strerror})"
                raise ResourceError(f"{param} {port} {why}; choose another port.", param=param) from e
