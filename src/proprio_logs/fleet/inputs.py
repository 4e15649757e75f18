"""Which recordings a fleet job covers: files, folders searched recursively, globs, list files.

A folder with ``metadata.yaml`` (or files named as one split bag) is one rosbag2 recording; any other folder is searched for
``.mcap`` and ``.bag`` files and rosbag2 folders, each one recording (a folder of unrelated
``.mcap`` files is many recordings, not one). Hidden entries (a leading ``.``: temporary files
of interrupted writes, VCS folders) are never recordings.

Each path found is a `Found`: it remembers the root it was found under (the folder given, or a
glob's fixed prefix), which its dataset id is relative to (`proprio_logs.fleet.ids`), and a
folder that could not be searched (no permission) is returned as a `Found` with its
``problem``, so that it fails as its own input while the rest of the job goes on.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterable, Sequence
from pathlib import Path, PosixPath

from proprio_logs.api import is_rosbag2, split_bag_files
from proprio_logs.errors import InputError

RECORDING_SUFFIXES = (".mcap", ".bag")
_GLOB_CHARS = frozenset("*?[")


class Found(PosixPath):
    """A recording path as `expand_inputs` found it.

    ``base``: the folder or glob prefix it was found under (its id is the path relative to
    it); None for a path given directly (its id is its name). ``problem``: why it could not be
    searched (an unreadable folder), a one-line message; None when it is an ordinary input.
    A Found equals the plain path it names; paths derived from it (``.parent``) are plain.
    """

    base: Path | None = None
    problem: str | None = None


def found(path: str | Path, base: Path | None = None, problem: str | None = None) -> Found:
    f = Found(path)
    f.base, f.problem = base, problem
    return f


def _unreadable(folder: Path | str, err: OSError) -> str:
    why = err.strerror or type(err).__name__
    return f"Cannot read folder {os.path.abspath(folder)} ({why}); its recordings were not searched. Fix its permissions and run again."


def is_rosbag2_folder(path: Path) -> bool:
    """A folder that is one rosbag2 recording: its ``metadata.yaml`` says so (`is_rosbag2`), or
    without one, its files are named as one bag split over several
    (`proprio_logs.ingest.bag.rosbag2.split_bag_files`). Raises `OSError` for a folder that cannot
    be listed."""
    if not os.path.isdir(path):
        return False
    return is_rosbag2(path) or split_bag_files(path) is not None


def find_recordings(folder: Path, base: Path | None = None) -> list[Path]:
    """Recordings under ``folder`` in sorted path order; a rosbag2 folder is one and not searched.

    Every path is a `Found` with ``base`` (default: ``folder``); a folder that cannot be listed
    is one `Found` with its ``problem``, and the search goes on beside it."""
    base = Path(folder) if base is None else base
    try:
        if is_rosbag2_folder(folder):
            return [found(folder, base)]
    except OSError as e:
        return [found(folder, base, _unreadable(folder, e))]
    out: list[Path] = []

    def failed(e: OSError) -> None:
        where = e.filename if e.filename is not None else folder
        out.append(found(where, base, _unreadable(where, e)))

    for root, dirs, files in os.walk(folder, onerror=failed, followlinks=False):
        here = Path(root)
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        searched = []
        for d in dirs:
            try:
                bag = is_rosbag2_folder(here / d)
            except OSError as e:
                out.append(found(here / d, base, _unreadable(here / d, e)))
                continue
            if bag:
                out.append(found(here / d, base))
            else:
                searched.append(d)
        dirs[:] = searched
        out += [
            found(here / f, base)
            for f in sorted(files)
            if not f.startswith(".") and Path(f).suffix.lower() in RECORDING_SUFFIXES
        ]
    return sorted(out)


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


def glob_prefix(pattern: str) -> Path:
    """The folders of ``pattern`` before its first wildcard (``/data/fleet/**/*.mcap`` ->
    ``/data/fleet``; ``*.mcap`` -> ``.``): the root its matches' ids are relative to."""
    fixed = []
    for part in Path(pattern).parts:
        if _GLOB_CHARS & set(part):
            break
        fixed.append(part)
    return Path(*fixed) if fixed else Path(".")


def _is_glob(arg: str) -> bool:
    return not os.path.lexists(arg) and bool(_GLOB_CHARS & set(arg))


def _expand_one(arg: str) -> list[Path]:
    path = Path(arg)
    if os.path.isdir(path):
        found_here = find_recordings(path)
        if not found_here:
            raise InputError(
                f"Folder {path} holds no recording (.mcap, .bag or rosbag2 folder with metadata.yaml); check the path."
            )
        return found_here
    if _is_glob(arg):
        prefix = glob_prefix(arg)
        matches: list[Path] = []
        for m in sorted(glob.glob(arg, recursive=True)):
            matches += find_recordings(Path(m), prefix) if os.path.isdir(m) else [found(m, prefix)]
        if not matches:
            raise InputError(
                f"Pattern {arg!r} matches no recording; check it (quote it so the shell leaves it to proprio-logs)."
            )
        return matches
    return [found(path)]  # a file, or a missing path that fails as its own recording


def expand_inputs(args: Iterable[str | Path], *, from_list: Path | None = None) -> list[Path]:
    """Every recording named by ``args`` and ``from_list``, each once (first occurrence wins,
    with the root it was found under), as `Found` paths.

    A missing explicit path stays in the list (it fails as its own recording, not the job), as
    does a folder that cannot be searched (its ``problem`` says why); a folder without
    recordings or a glob matching none raises `InputError`, as does no input.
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

    def folder(a: Path) -> bool:
        try:
            return not is_rosbag2_folder(a) and os.path.isdir(a)
        except OSError:
            return True  # an unreadable folder: searched (and reported) as a folder

    return any(folder(Path(a)) or _is_glob(str(a)) for a in args)
