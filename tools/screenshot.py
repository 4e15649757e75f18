#!/usr/bin/env python3
"""Render an ``.rrd`` in a headless Rerun viewer and save a PNG of the whole window.

    .venv/bin/python tools/screenshot.py recording.rrd out.png [--time 12.5] [--size 1600x1000]

Runs the wheel's native viewer binary (``rerun_cli/rerun``, not the Python launcher, which
orphans the viewer when killed) as ``--headless`` on a free port, opens the file through
``rerun.experimental.ViewerClient``, waits for it to load, moves the time cursor and takes the
screenshot. Needs a Vulkan driver; on a machine without a GPU, Mesa's software one
(Debian: ``apt-get install mesa-vulkan-drivers libvulkan1``). Also prints what every view
reported (a view that failed to render lists an error there).

The README's picture (docs/view_interference.png) is made with:

    .venv/bin/proprio-logs view sample_logs/pepper_interference.mcap -o /tmp/pi.rrd
    .venv/bin/python tools/screenshot.py /tmp/pi.rrd docs/view_interference.png --time 12 --settle 7
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes.util
import glob
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class ScreenshotUnavailable(RuntimeError):
    """No viewer can render here (no Vulkan driver, no viewer binary); the message says why."""


@dataclass
class Screenshot:
    """A rendered PNG and what the viewer said while rendering it."""

    png: bytes
    views: dict[str, str] = field(default_factory=dict)
    """View name -> view class."""
    reports: dict[str, list[str]] = field(default_factory=dict)
    """View name -> ``severity: summary`` of every warning or error the view reported."""
    errors: list[str] = field(default_factory=list)
    """ERROR lines of the viewer's own log."""


def viewer_binary() -> Path:
    """The native viewer shipped in the installed rerun-sdk wheel."""
    import rerun_cli

    exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
    if not exe.is_file():
        raise ScreenshotUnavailable(f"the rerun-sdk wheel has no native viewer at {exe}")
    return exe


def vulkan_missing() -> str | None:
    """Why no Vulkan device can exist here, or None when a loader and a driver are installed."""
    if sys.platform != "linux":
        return None
    if ctypes.util.find_library("vulkan") is None:
        return "no Vulkan loader (libvulkan.so.1); install Debian's libvulkan1 and mesa-vulkan-drivers"
    icds = [p for d in ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d") for p in glob.glob(f"{d}/*.json")]
    if not icds and not os.environ.get("VK_ICD_FILENAMES") and not os.environ.get("VK_DRIVER_FILES"):
        return "no Vulkan driver (ICD); install Debian's mesa-vulkan-drivers"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def headless_viewer(size: tuple[int, int] = (1600, 1000), *, timeout_s: float = 60.0) -> Iterator[tuple[Any, int]]:
    """A headless native viewer on a free port: yields ``(ViewerClient, port)``; stopped on exit.

    Raises `ScreenshotUnavailable` when no viewer can start here (the reason in the message).
    """
    reason = vulkan_missing()
    if reason:
        raise ScreenshotUnavailable(reason)
    from rerun.experimental import ViewerClient

    exe = viewer_binary()
    port = _free_port()
    env = dict(os.environ, RERUN_ANALYTICS="0")
    log = tempfile.TemporaryFile()
    cmd = [str(exe), "--headless", "--window-size", f"{size[0]}x{size[1]}", "--port", str(port), "--hide-welcome-screen"]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + timeout_s
        client = None
        while client is None:
            if proc.poll() is not None:
                log.seek(0)
                tail = log.read().decode(errors="replace").strip().splitlines()[-3:]
                raise ScreenshotUnavailable(f"the headless viewer exited ({proc.returncode}): {' | '.join(tail)}")
            try:
                c = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                c.get_state()
                client = c
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        yield client, port
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
        log.close()


def wait_loaded(client: Any, *, timeout_s: float = 60.0) -> Any:
    """Poll until the viewer has loaded everything and a recording has timelines; returns the state."""
    deadline = time.monotonic() + timeout_s
    while True:
        state = client.get_state()
        if not state.loading and state.recordings and state.recordings[0].timelines:
            return state
        if time.monotonic() > deadline:
            raise TimeoutError(f"the viewer did not finish loading in {timeout_s} s")
        time.sleep(0.2)


def capture(client: Any, *, time_s: float | None = None, settle_s: float = 1.0) -> Screenshot:
    """Move the cursor (``time`` timeline, seconds), wait ``settle_s``, take the shot and the reports."""
    if time_s is not None:
        client.set_time("time", duration=float(time_s), play_state="paused")
    time.sleep(settle_s)
    png = client.take_screenshot()
    state = client.get_state()
    return Screenshot(
        png=png,
        views={v.name: v.view_class for v in state.views},
        reports={v.name: [f"{r.severity}: {r.summary}" for r in v.reports] for v in state.views},
        errors=[e.message for e in client.get_logs() if e.level == "ERROR"],
    )


def screenshot(
    rrd: Path,
    *,
    size: tuple[int, int] = (1600, 1000),
    time_s: float | None = None,
    timeout_s: float = 60.0,
    settle_s: float = 1.0,
) -> Screenshot:
    """Render ``rrd`` headless; the cursor goes to ``time_s`` on the ``time`` timeline if given.

    Raises `ScreenshotUnavailable` when no viewer can start here (the reason in the message).
    """
    with headless_viewer(size, timeout_s=timeout_s) as (client, _):
        client.open(str(Path(rrd).resolve()))
        wait_loaded(client, timeout_s=timeout_s)
        return capture(client, time_s=time_s, settle_s=settle_s)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--time", type=float, default=None, help="cursor position, seconds from the start")
    ap.add_argument("--size", default="1600x1000", help="window size WxH")
    ap.add_argument("--settle", type=float, default=1.0, help="seconds to wait before the shot (6 lets start-up toasts fade)")
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.lower().split("x"))
    os.environ.setdefault("RERUN_ANALYTICS", "0")
    try:
        shot = screenshot(a.rrd, size=(w, h), time_s=a.time, settle_s=a.settle)
    except ScreenshotUnavailable as e:
        print(f"error: cannot render here: {e}", file=sys.stderr)
        return 2
    a.out.write_bytes(shot.png)
    for name, cls in shot.views.items():
        rep = "; ".join(shot.reports.get(name, [])) or "ok"
        print(f"{cls:>14}  {name}: {rep}")
    for e in shot.errors:
        print(f"viewer error: {e}", file=sys.stderr)
    print(f"wrote {a.out} ({len(shot.png)} bytes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
