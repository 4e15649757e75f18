"""The dataset folder ``OUT/``: ours, one job at a time, written only inside.

- Ours: the marker every folder output of ours carries (`proprio_logs._io.MARKER`, kind
  ``dataset``, with the command whose parts it holds) says proprio-logs made the folder. A non-empty folder without it holds someone else's files, which
  a job would mix with or replace (``summary.parquet`` is a common name), so it is refused, with
  ``--force`` too: ``--force`` redoes our parts, it never deletes a user's files. A dataset
  written before the marker (only a summary, ``deviations.parquet`` and ``recording=*`` parts
  carrying our metadata) is taken as ours and marked.
- One job at a time: ``OUT/.lock`` is held with ``flock`` for the whole job, by the driver (its
  workers, local or Ray, only write parts). The kernel drops the lock when the process ends,
  however it ends (SIGKILL too), so there is no stale lock to clean up; a second job fails at
  once, naming the first's pid.
- Inside: a part's folder ``recording=<id>`` is used only when it is a real folder directly in
  ``OUT/``, never a symbolic link, whose target could be anywhere.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from proprio_logs.api import MARKER, is_rosbag2, mark_ours, read_marker
from proprio_logs.errors import OutputError

META_KEY = "proprio_logs.fleet"
LOCK = ".lock"
PART = "part-0.parquet"
PREFIX = "recording="
SUMMARY = "summary.parquet"
DEVIATIONS = "deviations.parquet"


def read_part_meta(path: Path) -> dict | None:
    """What made an existing part (its footer's ``META_KEY``); None for a missing or unreadable part."""
    try:
        raw = (pq.read_schema(path).metadata or {}).get(META_KEY.encode())
        return json.loads(raw) if raw else None
    except (OSError, ValueError, pa.ArrowException):
        return None


def _summary_is_ours(path: Path) -> bool:
    try:
        return {"recording", "path", "status", "error"} <= set(pq.read_schema(path).names)
    except (OSError, ValueError, pa.ArrowException):
        return False


def partition(out: Path, recording: str) -> Path:
    return Path(out) / f"{PREFIX}{recording}"


def part_path(out: Path, recording: str) -> Path:
    return partition(out, recording) / PART


def partition_problem(out: Path, recording: str) -> str | None:
    """Why ``OUT/recording=<id>`` cannot take a part (a symbolic link, not a folder); None when it
    is a real folder inside ``out`` or does not exist yet."""
    d = partition(out, recording)
    try:
        mode = os.lstat(d).st_mode
    except FileNotFoundError:
        return None
    except OSError as e:
        return f"{d} cannot be read ({e.strerror}); fix its permissions and run again."
    if stat.S_ISLNK(mode):
        return f"{d} is a symbolic link; parts are written only inside {out}/, so remove the link and run again."
    if not stat.S_ISDIR(mode):
        return f"{d} is not a folder; parts are written only into folders of {out}/, so remove it and run again."
    return None


def make_partition(out: Path, recording: str) -> Path:
    """``OUT/recording=<id>``, made if needed; `OutputError` if it is a link or not a folder."""
    d = partition(out, recording)
    with contextlib.suppress(FileExistsError):
        os.mkdir(d)
    problem = partition_problem(out, recording)
    if problem is None and os.path.realpath(d) != os.path.join(os.path.realpath(out), d.name):
        problem = f"{d} resolves outside {out}/; parts are written only inside it."
    if problem is not None:
        raise OutputError(problem)
    return d


def remove_part(out: Path, recording: str) -> bool:
    """Delete our part of ``recording`` (and its folder, once empty); a folder that is a link,
    or any file there but our part, is left alone. True if a part was removed."""
    if partition_problem(out, recording) is not None:
        return False
    try:
        os.unlink(part_path(out, recording))
    except FileNotFoundError:
        return False
    except OSError as e:
        raise OutputError(f"Cannot remove {part_path(out, recording)} ({e.strerror}).") from e
    with contextlib.suppress(OSError):  # not empty: someone else's files stay
        os.rmdir(partition(out, recording))
    return True


def partitions(out: Path) -> list[str]:
    """Ids of the ``recording=<id>`` folders in ``out`` (links included), sorted."""
    try:
        names = os.listdir(out)
    except FileNotFoundError:
        return []
    except OSError as e:
        raise OutputError(f"Cannot read the dataset folder {out} ({e.strerror}).", param="output") from e
    return sorted(n[len(PREFIX) :] for n in names if n.startswith(PREFIX))


def _temporary(name: str) -> bool:
    return name.startswith(".") and name.endswith(".part")  # `atomic_path` of an interrupted write


def _earlier_dataset(out: Path, names: list[str]) -> bool:
    """A dataset written before the marker: nothing but our files, one at least with our metadata."""
    ours = False
    for name in names:
        path = out / name
        if name in (SUMMARY, DEVIATIONS, LOCK) or _temporary(name):
            ours = ours or (name == SUMMARY and _summary_is_ours(path))
        elif name.startswith(PREFIX) and partition_problem(out, name[len(PREFIX) :]) is None:
            inside = os.listdir(path)
            if any(n != PART and not _temporary(n) for n in inside):
                return False
            ours = ours or (PART in inside and read_part_meta(path / PART) is not None)
        else:
            return False
    return ours


def _read_marker(out: Path) -> dict | None:
    """The dataset marker's document; None without one; {} for a marker of another kind of output."""
    if not os.path.lexists(out / MARKER):
        return None
    doc = read_marker(out)
    return doc if doc is not None and doc.get("kind") == "dataset" else {}


def _check_folder(out: Path) -> None:
    """``out`` can hold the dataset: new, empty, or ours (see the module's docstring)."""
    if os.path.lexists(out) and not os.path.isdir(out):
        raise OutputError(
            f"Output {out} is a file; the dataset of many recordings needs a folder (end -o with '/').", param="output"
        )
    if is_rosbag2(out):
        raise OutputError(f"Output {out} is a rosbag2 folder; write the dataset into another folder.", param="output")
    marker = _read_marker(out) if os.path.isdir(out) else None
    if marker == {}:
        raise OutputError(
            f"Output {out} is another kind of proprio-logs output; write the dataset into another folder.",
            param="output",
        )
    if not os.path.isdir(out) or marker is not None:
        return
    try:
        names = sorted(n for n in os.listdir(out) if n != LOCK and not _temporary(n))
    except OSError as e:
        raise OutputError(f"Cannot read the dataset folder {out} ({e.strerror}).", param="output") from e
    if names and not _earlier_dataset(out, names):
        raise OutputError(
            f"{out}/ holds files proprio-logs did not write; choose an empty or new folder.", param="output"
        )


def _lock(out: Path) -> int:
    path = out / LOCK
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
    except OSError as e:
        raise OutputError(f"Cannot open the dataset's lock file {path} ({e.strerror}).", param="output") from e
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
        os.close(fd)
        if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise OutputError(f"Cannot lock the dataset folder {out} ({e.strerror}).", param="output") from e
        pid = f" (pid {holder})" if holder.isdigit() else ""
        raise OutputError(
            f"{out}/ is in use by another proprio-logs job{pid}; wait for it to end, or write into another folder.",
            param="output",
        ) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


def _claim(out: Path, command: str) -> None:
    """Mark ``out`` as a ``command`` dataset; `OutputError` if it holds another command's."""
    marker = _read_marker(out)
    if marker is None:  # new, empty, or written before the marker: its parts say which command
        metas = (read_part_meta(part_path(out, r)) for r in partitions(out))
        found = {m.get("options", {}).get("command") for m in metas if m} - {None}
        if len(found) > 1:
            raise OutputError(f"Folder {out} holds parts of several commands; write into another folder.")
        marker = {"command": next(iter(found), command)}
        mark_ours(out, "dataset", fixed=False, command=marker["command"])
    other = marker.get("command")
    if other is not None and other != command:
        raise OutputError(
            f"Folder {out} holds a dataset of '{other}'; write the '{command}' one into another folder.", param="output"
        )


@contextlib.contextmanager
def dataset_folder(out: Path, command: str) -> Iterator[Path]:
    """Hold ``out`` for one job of ``command``: checked, made, locked and marked; the lock is
    released when the block ends (or the process does). `OutputError` before any work."""
    out = Path(out)
    _check_folder(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"Cannot make the dataset folder {out} ({e.strerror}).", param="output") from e
    fd = _lock(out)
    try:
        _claim(out, command)
        yield out
    finally:
        os.close(fd)
