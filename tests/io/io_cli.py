"""Running the real console script as a user does, and reading what it left (tests/io helpers)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

EXE = str(Path(sys.executable).parent / "proprio-logs")
SAMPLE = Path(__file__).parents[2] / "sample_logs" / "pepper_interference.mcap"


def cli(*args: str | Path, cwd: Path, prefix: Sequence[str] = (), timeout: float = 600) -> subprocess.CompletedProcess:
    """``proprio-logs ARGS`` as a user runs it (``prefix``: a command to run it under)."""
    env = {k: v for k, v in os.environ.items() if k not in ("RUST_LOG", "PROPRIO_LOGS_DEBUG")}
    env["RERUN_ANALYTICS"] = "0"
    return subprocess.run(
        [*prefix, EXE, *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def error_lines(stderr: str) -> list[str]:
    """The error lines of a run's stderr (warnings and ``model: ...`` are no errors)."""
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def tree(folder: Path) -> dict[str, bytes | None]:
    """Every entry under ``folder`` with its bytes (None for a folder)."""
    return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes()) for p in sorted(folder.rglob("*"))}
