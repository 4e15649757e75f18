"""Safe output writing: atomic replace, never over an input, ``--force`` over our own outputs only.

- A file output is written beside its target and renamed onto it (`atomic_path`, `staged_output`);
  ``--force`` replaces an existing regular file, never a folder, a pipe or a device.
- A folder output (a rosbag2 bag, a dataset) is built in a hidden folder beside its target and
  swapped in with two renames (`replace_dir_atomically`); it carries a marker file, `MARKER`
  (`mark_ours`), and ``--force`` replaces an existing folder only if it carries one and holds
  nothing the marker does not list (`check_ours`): a user's folder, or notes added to a bag we
  wrote, are never deleted.
- A write the machine refuses (permission, read-only or full file system, quota) is the user's
  `OutputError` naming the output and its flag (`output_errors`), not a bug; `environment_errno`
  and `os_error_text` say the same of any other `OSError` (the CLI's last resort, a fleet job's
  failed input).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import stat
import tempfile
import uuid
from collections.abc import Iterable, Iterator
from importlib import metadata
from pathlib import Path

from proprio_logs.errors import OutputError

MARKER = ".proprio-logs"
"""The file in every folder output proprio-logs writes: JSON ``{"tool": "proprio-logs", "kind":
..., "version": ..., "files": [...]}`` (``files``: the folder's entries as written, or null for a
folder that grows, such as a dataset). Readers of the folder (rosbags, rosbag2) ignore it."""

_TOOL = "proprio-logs"

_REASONS = {
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.EROFS: "the file system is read-only",
    errno.ENOSPC: "no space left on the device",
    errno.EDQUOT: "disk quota exceeded",
    errno.EFBIG: "the file is too large for its file system",
    errno.EIO: "input/output error (a failing disk or a lost network mount)",
    errno.ENOENT: "no such file or folder",
    errno.ENOTDIR: "a part of the path is not a folder",
    errno.EISDIR: "it is a folder",
    errno.ENAMETOOLONG: "the name is too long",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EBUSY: "it is busy (in use or a mount point)",
    errno.ETXTBSY: "it is busy (in use or a mount point)",
    errno.EMFILE: "too many open files",
    errno.ENFILE: "too many open files",
    errno.ENOMEM: "out of memory",
    errno.EXDEV: "it is on another file system",
    errno.EADDRINUSE: "the port is in use",
    errno.EADDRNOTAVAIL: "the address is not available here",
    errno.ESTALE: "a stale network file handle",
}
ENVIRONMENT_ERRNOS = frozenset(_REASONS)
"""``errno`` values that say the machine refused (permissions, space, mounts, ports): the user's
to fix, never a bug in proprio-logs."""

_ERRNO_IN_TEXT = re.compile(r"\(os error (\d+)\)|\[errno (\d+)\]", re.IGNORECASE)
_SQLITE_FULL = ("database or disk is full", "disk i/o error")


def environment_errno(e: BaseException) -> int | None:
    """The ``errno`` of ``e`` or of an error it was raised from, if it is one of
    `ENVIRONMENT_ERRNOS`; None otherwise. Libraries that wrap the OS error (polars, rerun: ``(os
    error 28)`` in their text; SQLite: ``database or disk is full``) count too."""
    seen: set[int] = set()
    cur: BaseException | None = e
    while cur is not None and id(cur) not in seen:
        seen.add(id(cur))
        code = cur.errno if isinstance(cur, OSError) else None
        text = str(cur)
        if code is None:
            m = _ERRNO_IN_TEXT.search(text)
            code = int(m.group(1) or m.group(2)) if m else None
        if code is None and any(s in text.lower() for s in _SQLITE_FULL):
            code = errno.ENOSPC
        if code in ENVIRONMENT_ERRNOS:
            return code
        cur = cur.__cause__ or cur.__context__
    return None


def os_error_reason(code: int) -> str:
    """What ``errno`` ``code`` means, as a phrase for a sentence."""
    return _REASONS.get(code) or os.strerror(code)


def os_error_text(e: OSError) -> str:
    """One line for an `OSError` of the machine's (`environment_errno`): the path and the reason,
    said as the user's to fix ("Cannot use /data/x: permission denied.")."""
    code = environment_errno(e) or e.errno or 0
    where = f" {e.filename}" if e.filename is not None else ""
    if code == errno.EADDRINUSE:
        return f"Cannot listen{where}: the port is in use by another program; choose another port."
    return f"Cannot use{where}: {os_error_reason(code)}."


def write_error(out: Path, code: int, param: str = "output") -> OutputError:
    """The `OutputError` for the machine refusing (``errno`` ``code``) to write ``out``."""
    hint = {
        errno.EACCES: "choose a folder this user can write",
        errno.EPERM: "choose a folder this user can write",
        errno.EROFS: "choose a folder on a writable disk",
        errno.ENOSPC: "free some space or choose another disk",
        errno.EDQUOT: "free some space or choose another disk",
    }.get(code)
    return OutputError(f"Cannot write {out}: {os_error_reason(code)}{'; ' + hint if hint else ''}.", param=param)


def _about(e: BaseException, paths: Iterable[Path]) -> bool:
    """Whether ``e`` names one of ``paths`` or a path inside one (or names no path): an error
    reading another file inside a ``with`` block that writes is not the output's."""
    names = [n for n in (getattr(e, "filename", None), getattr(e, "filename2", None)) if n is not None]
    mine = [os.path.abspath(p) for p in paths]
    for n in map(os.path.abspath, map(str, names)):
        if any(n == p or n.startswith(p.rstrip(os.sep) + os.sep) for p in mine):
            return True
    return not names


@contextlib.contextmanager
def output_errors(out: Path, *paths: Path, param: str = "output") -> Iterator[None]:
    """Turn the machine's refusal to write ``out`` (or its temporaries ``paths``: permission,
    read-only or full file system, see `environment_errno`) into the user's `OutputError`
    ("Cannot write OUT: no space left on the device; ...", ``param`` naming its flag)."""
    try:
        yield
    except OutputError:
        raise
    except Exception as e:
        code = environment_errno(e)
        if code is None or not _about(e, (out, *paths)):
            raise
        raise write_error(Path(out), code, param) from e


def _real(path: Path) -> Path:
    """``path`` with links resolved as far as they go; a link loop is left for its reader to report."""
    return Path(os.path.realpath(path))


# ---------------------------------------------------------------- our folders
def mark_ours(folder: Path, kind: str, *, fixed: bool = True, **about: str) -> None:
    """Write `MARKER` into ``folder`` (atomically): proprio-logs wrote it, as a ``kind``
    (``"rosbag2"``, ``"dataset"``), with ``about`` (a dataset's ``command``). ``fixed``: the folder
    is complete as it is, and its present entries are listed (anything added later is someone
    else's and stops ``--force``); False for a folder that grows (a dataset), where the marker
    lists nothing."""
    folder = Path(folder)
    try:
        version = metadata.version(_TOOL)
    except metadata.PackageNotFoundError:
        version = "unknown"
    files = sorted(p.name for p in folder.iterdir() if p.name != MARKER) if fixed else None
    doc = {"tool": _TOOL, "kind": kind, "version": version, "files": files, **about}
    with atomic_path(folder / MARKER) as tmp:
        tmp.write_text(json.dumps(doc), encoding="utf-8")


def read_marker(folder: Path) -> dict | None:
    """``folder``'s `MARKER` document, or None if it has none (a regular file, not a link, holding
    our JSON)."""
    path = Path(folder) / MARKER
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode) or path.stat().st_size > 1 << 20:
            return None
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("tool") == _TOOL else None


def is_ours(folder: Path, kind: str | None = None) -> bool:
    """Whether ``folder`` is a real folder (not a link) that proprio-logs wrote (`MARKER`), of
    ``kind`` if given."""
    folder = Path(folder)
    if folder.is_symlink() or not folder.is_dir():
        return False
    doc = read_marker(folder)
    return doc is not None and (kind is None or doc.get("kind") == kind)


def foreign_entries(folder: Path) -> list[str]:
    """Entries of a folder of ours that its marker does not list (added by someone else); none for
    a folder that grows (marker without a list)."""
    doc = read_marker(folder) or {}
    files = doc.get("files")
    if not isinstance(files, list):
        return []
    return sorted(p.name for p in Path(folder).iterdir() if p.name != MARKER and p.name not in files)


def check_ours(folder: Path, *, param: str = "output") -> None:
    """`OutputError` unless ``folder`` is ours to replace: it carries `MARKER` and holds nothing
    else than it lists. A folder proprio-logs wrote before the marker existed has none; the
    message says to remove it by hand."""
    folder = Path(folder)
    if not is_ours(folder):
        raise OutputError(
            f"Output {folder} is a folder proprio-logs did not write (it has no {MARKER} marker), and --force "
            "replaces only our own outputs; choose another output, or remove the folder by hand if it is an "
            "old output of ours.",
            param=param,
        )
    extra = foreign_entries(folder)
    if extra:
        names = ", ".join(extra[:5]) + (f" and {len(extra) - 5} more" if len(extra) > 5 else "")
        raise OutputError(
            f"Output {folder} holds files proprio-logs did not write ({names}), which --force would delete; "
            "move them out or choose another output.",
            param=param,
        )


# ---------------------------------------------------------------- checks before work
def check_output(
    out: Path,
    *,
    inputs: Iterable[Path] = (),
    force: bool = False,
    param: str = "output",
    folder: bool | None = None,
) -> Path:
    """Validate an output path before any work is done.

    Raises `OutputError` if ``out`` is one of ``inputs`` or a folder holding one (inputs are never
    modified); exists and ``force`` is False; exists and is not ours to replace: a folder that is
    no output of ours (`check_ours`), any folder where ``folder`` is False (a file output), a file
    where ``folder`` is True (a folder output), or a pipe, socket or device; or its folder does
    not exist or cannot be written. Its ``param`` is ``param``, the caller's name for the path
    (``output``, ``json_file``, ...), which the CLI says as its flag. ``folder`` None: either kind.
    """
    out = Path(out)
    resolved = _real(out)
    for p in inputs:
        real = _real(Path(p))
        if real == resolved:
            raise OutputError(
                f"Output {out} is an input file; inputs are never overwritten. Choose another output.", param=param
            )
        if resolved in real.parents and resolved.is_dir():
            raise OutputError(
                f"Output {out} is a folder holding the input {p}; inputs are never overwritten. Choose another output.",
                param=param,
            )
    if out.exists():
        if not force:
            raise OutputError(f"Output {out} exists; pass --force to replace it.", param=param)
        _check_replaceable(out, folder, param)
    if not resolved.parent.is_dir():
        raise OutputError(f"Folder {out.parent} of output {out} does not exist.", param=param)
    if not os.access(resolved.parent, os.W_OK | os.X_OK):
        read_only = bool(os.statvfs(resolved.parent).f_flag & os.ST_RDONLY)
        raise write_error(out, errno.EROFS if read_only else errno.EACCES, param)
    return out


def _check_replaceable(out: Path, folder: bool | None, param: str) -> None:
    mode = out.stat().st_mode
    if stat.S_ISDIR(mode):
        if folder is False:
            raise OutputError(
                f"Output {out} is a folder; --force replaces a file, never a folder. Give a file name "
                f"(such as {out / 'NAME'}) or choose another output.",
                param=param,
            )
        check_ours(out, param=param)
    elif not stat.S_ISREG(mode):
        raise OutputError(
            f"Output {out} is no regular file (a pipe, socket or device); --force replaces only files and "
            "our own output folders. Choose another output.",
            param=param,
        )
    elif folder is True:
        raise OutputError(
            f"Output {out} is a file, and this output is a folder; --force replaces only a folder proprio-logs "
            "wrote. Choose another output.",
            param=param,
        )


# ---------------------------------------------------------------- writing
def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _replace_file(tmp: Path, out: Path, param: str) -> None:
    """Rename the finished file ``tmp`` onto ``out``, which may be a file, never a folder."""
    if out.is_dir() and not out.is_symlink():
        raise OutputError(f"Output {out} is a folder; --force replaces a file, never a folder.", param=param)
    os.replace(tmp, out)


@contextlib.contextmanager
def atomic_path(out: Path, *, param: str = "output") -> Iterator[Path]:
    """Yield a temporary path beside ``out``; on success it is renamed onto ``out``.

    On error the temporary file is removed and ``out`` is left as it was. The machine's refusal
    to write (`output_errors`) is an `OutputError` naming ``out`` and ``param``.
    """
    out = Path(out)
    with output_errors(out, out.parent, param=param):
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        with output_errors(out, tmp_path, param=param):
            yield tmp_path
            if tmp_path.is_file():
                # mkstemp creates 0600; an output gets the mode a plain open() would give it.
                tmp_path.chmod(0o666 & ~_umask())
            _replace_file(tmp_path, out, param)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def replace_dir_atomically(
    built: Path, out: Path, *, kind: str | None = None, force: bool = True, param: str = "output"
) -> Path:
    """Put the finished folder ``built`` (on ``out``'s file system, e.g. beside it) at ``out``.

    ``kind``: mark ``built`` as ours first (`mark_ours`, a complete folder). An existing ``out``
    is replaced only with ``force`` and only if it is ours (`check_ours`): it is renamed aside,
    ``built`` renamed onto ``out``, then the old one deleted; a failure in between puts the old
    one back. Returns ``out``.
    """
    built, out = Path(built), Path(out)
    with output_errors(out, built, param=param):
        if kind is not None:
            mark_ours(built, kind)
        if not os.path.lexists(out):
            os.rename(built, out)
            return out
        if not force:
            raise OutputError(f"Output {out} exists; pass --force to replace it.", param=param)
        if out.is_symlink() or not out.is_dir():
            raise OutputError(
                f"Output {out} is no folder; --force replaces only a folder proprio-logs wrote. Choose another output.",
                param=param,
            )
        check_ours(out, param=param)
        old = out.with_name(f".{out.name}.{uuid.uuid4().hex[:8]}.old.part")
        os.rename(out, old)
        try:
            os.rename(built, out)
        except BaseException:
            os.rename(old, out)
            raise
    shutil.rmtree(old, ignore_errors=True)
    return out


class StagedOutput:
    """An output a writer makes at `path`, in a fresh hidden folder beside ``out``, moved onto
    ``out`` by `commit` (a file by one rename, a folder by `replace_dir_atomically`, marked as a
    ``kind``) or dropped by `discard`, leaving ``out`` as it was. For writers that create their
    path themselves (rosbags' bag writers) and outlive a ``with`` block; see `staged_output`."""

    def __init__(self, out: Path, *, kind: str = "folder", param: str = "output") -> None:
        self.out, self.kind, self.param = Path(out), kind, param
        self.stage = self.out.parent / f".{self.out.name}.{uuid.uuid4().hex[:8]}.part"
        with output_errors(self.out, self.out.parent, param=param):
            self.stage.mkdir()
        self.path = self.stage / self.out.name

    def commit(self) -> Path:
        """Move the finished output onto ``out``; returns ``out``."""
        try:
            if self.path.is_dir():
                replace_dir_atomically(self.path, self.out, kind=self.kind, param=self.param)
            else:
                with output_errors(self.out, self.stage, param=self.param):
                    _replace_file(self.path, self.out, self.param)
        finally:
            self.discard()
        return self.out

    def discard(self) -> None:
        """Drop what was written; ``out`` is left as it was."""
        shutil.rmtree(self.stage, ignore_errors=True)


@contextlib.contextmanager
def staged_output(out: Path, *, kind: str = "folder", param: str = "output") -> Iterator[Path]:
    """A path (not yet existing) for a writer to make a file or folder at; moved onto ``out`` on
    success (`StagedOutput`), dropped on error."""
    staged = StagedOutput(out, kind=kind, param=param)
    try:
        with output_errors(out, staged.stage, param=param):
            yield staged.path
    except BaseException:
        staged.discard()
        raise
    staged.commit()


# ---------------------------------------------------------------- naming
def is_rosbag2(path: Path | str) -> bool:
    """A rosbag2 bag's folder: it holds a ``metadata.yaml``. The one test of it for readers and
    writers alike (here, below ingest, because outputs ask it too: a folder of outputs is none)."""
    return os.path.isfile(os.path.join(path, "metadata.yaml"))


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
    elif output.is_dir() and not is_rosbag2(output):  # a folder of outputs, not a rosbag2 output
        targets = [output / default_output(r, suffix).name for r in recordings]
    else:
        targets = [output]
    dup = sorted({t.name for t in targets if targets.count(t) > 1})
    if dup:
        raise OutputError(f"Recordings would share the output name(s) {dup}; write them separately.", param=param)
    for t in targets:
        check_output(t, inputs=recordings, force=force, param=param)
    return targets
