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


def check_output(out: Path, *, inputs: Iterable[Path] = (), force: bool = False, param: str = "output") -> Path:
    """Validate an output path before any work is done.

    Raises `OutputError` if ``out`` is one of ``inputs`` (inputs are never modified), or exists
    and ``force`` is False, or its folder does not exist; its ``param`` is ``param``, the
    caller's name for the path (``output``, ``json_file``, ...), which the CLI says as its flag.
    """
    out = Path(out)
    resolved = _real(out)
    for p in inputs:
        if _real(Path(p)) == resolved:
            raise OutputError(
                f"Output {out} is an input file; inputs are never overwritten. Choose another output.", param=param
            )
    if out.exists() and not force:
        raise OutputError(f"Output {out} exists; pass --force to replace it.", param=param)
    if not resolved.parent.is_dir():
        raise OutputError(f"Folder {out.parent} of output {out} does not exist.", param=param)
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


def default_output(recording: Path, suffix: str) -> Path:
    """The one output-naming rule: ``<rec stem><suffix>`` beside the input (``run.mcap`` with
    ``.labels.parquet`` is ``run.labels.parquet``; a rosbag2 folder ``run/`` gives ``run<suffix>``
    beside the folder)."""
    rec = Path(recording)
    stem = rec.name[: -len(rec.suffix)] if rec.suffix and not rec.is_dir() else rec.name
    return rec.with_name(f"{stem}{suffix}")


def output_targets(
    recordings: list[Path], output: Path | None, suffix: str, *, force: bool = False, param: str = "output"
) -> list[Path]:
    """One checked output per recording: ``output`` for one, ``output/<default name>`` when
    ``output`` is a folder (not a rosbag2 bag), else `default_output` beside each input.

    `OutputError` (its ``param`` as for `check_output`) if several recordings get one file, two
    share a name, or `check_output` refuses one.
    """
    if output is not None and len(recordings) > 1 and not output.is_dir():
        raise OutputError(
            f"With {len(recordings)} recordings, the output must be an existing folder (one output per recording); "
            f"got {output}.",
            param=param,
        )
    if output is None:
        targets = [default_output(r, suffix) for r in recordings]
    elif output.is_dir() and not (output / "metadata.yaml").is_file():  # a folder of outputs, not a rosbag2 output
        targets = [output / default_output(r, suffix).name for r in recordings]
    else:
        targets = [output]
    dup = sorted({t.name for t in targets if targets.count(t) > 1})
    if dup:
        raise OutputError(f"Recordings would share the output name(s) {dup}; write them separately.", param=param)
    for t in targets:
        check_output(t, inputs=recordings, force=force, param=param)
    return targets
