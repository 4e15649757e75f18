"""The real console script in a subprocess, and real file systems that refuse writes: a full and
a read-only tmpfs (mounted here; skipped where mounting is not permitted) and a folder root
cannot write once its capabilities are dropped (``setpriv``)."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest


def _mount(where: Path, size: str) -> None:
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.decode().strip() or r.returncode}); needs root")


def _umount(where: Path) -> None:
    subprocess.run(["umount", str(where)], check=True)


@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A folder on a tmpfs with not one byte free (a filler file took it all), holding old outputs
    ``old.parquet``, ``old.rrd`` and ``old.mcap``."""
    where = tmp_path / "full"
    _mount(where, "256k")
    try:
        for ext in ("parquet", "rrd", "mcap"):
            (where / f"old.{ext}").write_bytes(b"an old output")
        with open(where / "filler", "wb", buffering=0) as f:
            try:
                while True:
                    f.write(b"\0" * 4096)
            except OSError:
                pass
        yield where
    finally:
        _umount(where)


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A folder on a tmpfs remounted read-only, holding ``old.parquet`` (written before)."""
    where = tmp_path / "ro"
    _mount(where, "1m")
    try:
        (where / "old.parquet").write_bytes(b"an old output")
        subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)
        yield where
    finally:
        _umount(where)


@pytest.fixture
def unprivileged() -> list[str]:
    """A prefix that runs a command as root without the capabilities that override file
    permissions, so a 0555 folder refuses its writes as it does every other user's (none needed
    for another user)."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        pytest.skip("setpriv (util-linux) is absent: cannot drop root's override of file permissions")
    caps = "-dac_override,-dac_read_search,-fowner"
    prefix = ["setpriv", f"--inh-caps={caps}", f"--bounding-set={caps}"]
    if subprocess.run([*prefix, "true"], capture_output=True).returncode != 0:
        pytest.skip("setpriv cannot drop capabilities here")
    return prefix
