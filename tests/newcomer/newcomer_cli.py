"""The real console script as a newcomer runs it (tests/newcomer helpers): in a subprocess, with
optional extras hidden as if they were not installed."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

EXE = str(Path(sys.executable).parent / "proprio-logs")
ROOT = Path(__file__).parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_interference.mcap"
NAO = ROOT / "sample_logs" / "nao_script.mcap"
MODEL = ROOT / "models" / "pepper.onnx"

HIDE = '''
import importlib.abc, os, sys

class _Hidden(importlib.abc.MetaPathFinder):
    """Modules named in PROPRIO_LOGS_TEST_HIDE import as an uninstalled package does."""

    names = set(os.environ.get("PROPRIO_LOGS_TEST_HIDE", "").split(","))

    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] in self.names:
            raise ModuleNotFoundError(f"No module named {fullname!r}", name=fullname)
        return None

sys.meta_path.insert(0, _Hidden())
'''
"""A ``sitecustomize`` (imported at start-up from ``PYTHONPATH``, console scripts included) that
makes ``import torch`` and the like raise `ModuleNotFoundError`, as on a basic install."""


def env(tmp: Path | None = None, hide: Sequence[str] = (), **extra: str) -> dict[str, str]:
    """The user's environment: no debug re-raise, no Rerun analytics; ``hide``: modules made
    missing through a ``sitecustomize`` written into ``tmp``."""
    e = {k: v for k, v in os.environ.items() if k not in ("RUST_LOG", "PROPRIO_LOGS_DEBUG", "COLUMNS")}
    e["RERUN_ANALYTICS"] = "0"
    if hide:
        assert tmp is not None
        site = tmp / "hide-site"
        site.mkdir(exist_ok=True)
        (site / "sitecustomize.py").write_text(HIDE)
        e["PYTHONPATH"] = os.pathsep.join([str(site), *filter(None, [os.environ.get("PYTHONPATH")])])
        e["PROPRIO_LOGS_TEST_HIDE"] = ",".join(hide)
    return e | extra


def cli(
    *args: str | Path, cwd: Path, hide: Sequence[str] = (), timeout: float = 600, **extra: str
) -> subprocess.CompletedProcess:
    """``proprio-logs ARGS`` as a user runs it, in ``cwd``."""
    return subprocess.run(
        [EXE, *map(str, args)], cwd=cwd, env=env(cwd, hide, **extra), capture_output=True, text=True, timeout=timeout
    )


def error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def one_error(r: subprocess.CompletedProcess, *needles: str) -> str:
    """The run failed with exit 2 and one error line (no traceback, no "bug") holding every needle."""
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = error_lines(r.stderr)
    assert len(lines) == 1, r.stderr
    assert "This is a bug" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]
