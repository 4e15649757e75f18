"""Safe output writing: atomic replace, never over an input, never over a file without force."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from proprio_logs.errors import OutputError


def _real(path: Path) -> Path:
    """``path`` with links resolved as far as they go; a link loop is left for its reader to report."""
    return Path(os.path.realpath(path))


def check_output(out: Path, *, inputs: Iterable[Path] = (), force: bool = False) -> Path:
    """Validate an output path before any work is done.

    Raises `OutputError` if ``out`` is one of ``inputs`` (inputs are never modified), or exists
    and ``force`` is False, or its folder does not exist.
    """
    out = Path(out)
    resolved = _real(out)
    for p in inputs:
        if _real(Path(p)) == resolved:
            raise OutputError(f"Output {out} is an input file; inputs are never overwritten. Choose another -o.")
    if out.exists() and not force:
        raise OutputError(f"Output {out} exists; pass --force to replace it.")
    if not resolved.parent.is_dir():
        raise OutputError(f"Folder {out.parent} of output {out} does not exist.")
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(out: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``out``; on success it is renamed onto ``out``.

    On error the temporary file is removed and ``out`` is left as it was.
    """
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.is_file():
            # mkstemp creates 0600; an output gets the mode a plain open() would give it.
            tmp_path.chmod(0o666 & ~_umask())
        os.replace(tmp_path, out)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
