"""What ``train`` and ``evaluate`` share: fused frames read file by file under one progress bar."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from proprio_logs.api import load_frames as load
from proprio_logs.cli._common import failure
from proprio_logs.cli._progress import progress_bar
from proprio_logs.errors import ProprioLogsError


def load_frames(paths: list[Path], prof: Any, what: str, *, failed: list[dict] | None = None, **kw: Any) -> list:
    """`proprio_logs.api.load_frames` file by file under a bar on stderr: messages read
    per file, files done. With ``failed``, a recording that cannot be read is said on stderr,
    added to it as ``{"recording", "error"}`` and left out; without, its error is raised."""
    frames: list = []
    with progress_bar(len(paths), what) as track:
        for p in paths:
            try:
                frames += load([p], prof, progress=track.reading(Path(p).name), **kw)
            except (ProprioLogsError, OSError) as e:
                if failed is None:
                    raise
                failed.append(failure(e, p))
            track.advance(Path(p).name)
    return frames


def pct(x: float | None) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.2f}"
