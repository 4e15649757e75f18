"""What ``train`` and ``evaluate`` share: fused frames read file by file under one progress bar."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from proprio_logs.cli._progress import progress_bar


def load_frames(paths: list[Path], prof: Any, what: str, **kw: Any) -> list:
    """`proprio_logs.api.load_frames` file by file under a bar on stderr: messages read
    per file, files done."""
    from proprio_logs.api import load_frames as load

    frames: list = []
    with progress_bar(len(paths), what) as track:
        for p in paths:
            frames += load([p], prof, progress=track.reading(Path(p).name), **kw)
            track.advance(Path(p).name)
    return frames


def pct(x: float | None) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.2f}"
