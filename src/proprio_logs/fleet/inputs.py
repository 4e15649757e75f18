"""Which recordings a fleet job covers: files, folders searched recursively, globs, list files.

A folder with ``metadata.yaml`` (or files named as one split bag) is one rosbag2 recording; any other folder is searched for
``.mcap`` and ``.bag`` files and rosbag2 folders, each one recording (a folder of unrelated
``.mcap`` files is many recordings, not one). Hidden entries (a leading ``.``: temporary files
of interrupted writes, VCS folders) are never recordings.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from proprio_logs.errors import InputError

RECORDING_SUFFIXES = (".mcap", ".bag")
_GLOB_CHARS = frozenset("*?[")


def is_rosbag2_folder(path: Path) -> bool:
    """A folder that is one rosbag2 recording: its ``metadata.yaml`` says so, or without one, its
    files are named as one bag split over several (`proprio_logs.ingest.formats.split_bag_files`)."""
    from proprio_logs.ingest.formats import split_bag_files

    return path.is_dir() and ((path / "metadata.yaml").is_file() or split_bag_files(path) is not None)


def find_recordings(folder: Path) -> list[Path]:
    """Recordings under ``folder`` in sorted path order; a rosbag2 folder is one and not searched."""
    if is_rosbag2_folder(folder):
        return [folder]
    found: list[Path] = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        here = Path(root)
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        bags = [d for d in dirs if is_rosbag2_folder(here / d)]
        found += [here / d for d in bags]
        dirs[:] = [d for d in dirs if d not in bags]
        found += [
            here / f for f in sorted(files) if not f.startswith(".") and Path(f).suffix.lower() in RECORDING_SUFFIXES
        ]
    return sorted(found)


def read_list(path: Path) -> list[str]:
    """Entries of a ``--from-list`` file: one path, folder or glob per line; blank lines and
    ``#`` comments skipped; relative entries are relative to the list file's folder."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(
            f"Cannot read the list of recordings {path} ({err}); pass a UTF-8 text file, one path per line."
        ) from err
    base = Path(path).parent
    entries = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            entries.append(line if os.path.isabs(line) else str(base / line))
    return entries


def _expand_one(arg: str) -> list[Path]:
    path = Path(arg)
    if path.is_dir():
        found = find_recordings(path)
        if not found:
            raise InputError(
                f"Folder {path} holds no recording (.mcap, .bag or rosbag2 folder with metadata.yaml); check the path."
            )
        return found
    if not path.exists() and _GLOB_CHARS & set(arg):
        matches = sorted(glob.glob(arg, recursive=True))
        found = []
        for m in matches:
            p = Path(m)
            found += find_recordings(p) if p.is_dir() else [p]
        if not found:
            raise InputError(
                f"Pattern {arg!r} matches no recording; check it (quote it so the shell leaves it to proprio-logs)."
            )
        return found
    return [path]  # a file, or a missing path that fails as its own recording


def expand_inputs(args: Iterable[str | Path], *, from_list: Path | None = None) -> list[Path]:
    """Every recording named by ``args`` and ``from_list``, each once (first occurrence wins).

    A missing explicit path stays in the list (it fails as its own recording, not the job);
    a folder without recordings or a glob matching none raises `InputError`, as does no input.
    """
    entries: list[str] = [str(a) for a in args]
    if from_list is not None:
        entries += read_list(from_list)
    if not entries:
        raise InputError("No recordings given; pass files, folders or globs, or --from-list FILE.")
    seen: set[str] = set()
    out: list[Path] = []
    for entry in entries:
        for p in _expand_one(entry):
            key = os.path.realpath(p)
            if key not in seen:
                seen.add(key)
                out.append(p)
    return out


def is_many(args: Sequence[str | Path], *, from_list: Path | None = None) -> bool:
    """Whether ``args`` name more than single recording files: folders, globs or a list file."""
    if from_list is not None or len(args) > 1:
        return True
    return any(
        (Path(a).is_dir() and not is_rosbag2_folder(Path(a))) or (not Path(a).exists() and _GLOB_CHARS & set(str(a)))
        for a in args
    )
