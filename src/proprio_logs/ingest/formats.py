"""Which reader a path needs: sniffed from its content and layout, not trusted from its name.

Anything that is no regular file or folder (a named pipe, a socket, a device) is refused before
it is opened: reading a FIFO blocks until someone writes to it, which may be never.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from pathlib import Path

from proprio_logs.errors import RecordingError, UnsupportedFormatError
from proprio_logs.ingest.mcap.source import MAGIC as MCAP_MAGIC
from proprio_logs.ingest.mcap.source import McapSource
from proprio_logs.ingest.source import Source

BAG_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
SUPPORTED = "an MCAP file (.mcap), a ROS 1 bag (.bag), a rosbag2 folder or a lone rosbag2 .db3"
_SPECIAL = (
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def check_input(path: Path, *, what: str = "Recording", folder_ok: bool = True) -> None:
    """Refuse, without opening it, a path that is no regular file (or folder, if ``folder_ok``)."""
    try:
        mode = path.stat().st_mode
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise RecordingError(
                f"{what} {path} is a symbolic link loop (following it never reaches a file); "
                f"point the link at the recording."
            ) from err
        if err.errno in (errno.ENOENT, errno.ENOTDIR):
            if path.is_symlink():
                raise RecordingError(
                    f"{what} {path} is a symbolic link to {os.readlink(path)}, which does not exist; fix the link."
                ) from err
            raise RecordingError(f"{what} {path} does not exist; check the path.") from err
        raise RecordingError(
            f"{what} {path} cannot be read ({err.strerror}); check the path and its permissions."
        ) from err
    if stat.S_ISREG(mode) or (folder_ok and stat.S_ISDIR(mode)):
        return
    kind = next(
        (name for test, name in _SPECIAL if test(mode)), "a folder" if stat.S_ISDIR(mode) else "no regular file"
    )
    raise RecordingError(
        f"{what} {path} is {kind}, not a file; proprio-logs reads regular files"
        f"{' and rosbag2 folders' if folder_ok else ''}. Save the recording to a file and pass that."
    )


def _rosbag2_storage(folder: Path) -> tuple[str, list[Path]]:
    """Storage identifier and files of a rosbag2 folder, from its metadata.yaml."""
    from ruamel.yaml import YAML, YAMLError

    meta = folder / "metadata.yaml"
    fix = "Fix it, or move it out of the folder to read the folder's storage files without it."
    try:
        info = YAML(typ="safe").load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        storage = str(info.get("storage_identifier", ""))
        files = [folder / str(f) for f in info.get("relative_file_paths", [])]
        compression = str(info.get("compression_mode", "") or "")
    except UnicodeDecodeError as err:
        raise RecordingError(
            f"{meta} is not valid rosbag2 metadata (it is not UTF-8 text: byte 0x{err.object[err.start]:02x} at "
            f"position {err.start}). {fix}"
        ) from err
    except (OSError, YAMLError, KeyError, TypeError, AttributeError, ValueError) as err:
        detail = " ".join(str(err).split()) or type(err).__name__
        raise RecordingError(f"{meta} is not valid rosbag2 metadata ({detail}). {fix}") from err
    if compression:
        storage = storage + "+compressed"
    return storage, files


_SPLIT = re.compile(r"^(?P<name>.+)_(?P<k>\d+)\.(?P<ext>mcap|db3)$")


def split_bag_files(folder: Path) -> list[Path] | None:
    """The storage files of one rosbag2 bag split over several files, recognised without its
    metadata.yaml by rosbag2's naming (``<name>_0.mcap``, ``<name>_1.mcap``, ...: one name, one
    extension, indices 0..n-1), in index order; None when the folder's files are not that."""
    files = [f for f in Path(folder).iterdir() if f.suffix in (".mcap", ".db3") and not f.name.startswith(".")]
    found = [(_SPLIT.match(f.name), f) for f in files]
    if len(files) < 2 or any(m is None for m, _ in found):
        return None
    keys = {(m.group("name"), m.group("ext")) for m, _ in found if m is not None}
    order = sorted((int(m.group("k")), f) for m, f in found if m is not None)
    if len(keys) != 1 or [k for k, _ in order] != list(range(len(order))):
        return None
    return [f for _, f in order]


def open_source(path: Path | str) -> Source:
    """Open any supported recording as a `Source` (caller closes it)."""
    path = Path(path)
    check_input(path)
    if path.is_dir():
        from proprio_logs.ingest.bag.source import RosbagsSource

        if (path / "metadata.yaml").is_file():
            storage, files = _rosbag2_storage(path)
            for f in files:
                if os.path.lexists(f):
                    check_input(f, what="Storage file", folder_ok=False)
            if storage == "mcap" and files and all(f.is_file() for f in files):
                return McapSource(files, format="rosbag2-mcap")
            if storage.startswith("sqlite3") and _any_truncated(files):
                return RosbagsSource(path, format="rosbag2", files=files)
            return RosbagsSource(path, format="rosbag2" if storage.startswith("sqlite3") else "rosbag2-mcap")
        mcaps = sorted(path.glob("*.mcap"))
        for f in mcaps:
            check_input(f, what="Storage file", folder_ok=False)
        split = split_bag_files(path) if len(mcaps) > 1 else None
        if len(mcaps) > 1 and split is None:
            raise UnsupportedFormatError(
                f"Folder {path} holds {len(mcaps)} .mcap files but no metadata.yaml, and their names are not one "
                f"split bag's (<name>_0.mcap, <name>_1.mcap, ...): they are {len(mcaps)} recordings. Give one of "
                f"them, or give the folder to label, diff-control or evaluate, which read each as a recording."
            )
        if mcaps:
            src = McapSource(split or mcaps, format="rosbag2-mcap")
            if len(mcaps) > 1:
                src.warnings.append(f"{path} has no metadata.yaml: read its {len(mcaps)} .mcap files as one recording.")
            return src
        dbs = sorted(path.glob("*.db3"))
        if dbs:
            for f in dbs:
                check_input(f, what="Storage file", folder_ok=False)
            bag = RosbagsSource(path, format="rosbag2", files=dbs)
            what = "its .db3 file" if len(dbs) == 1 else f"its {len(dbs)} .db3 files as one recording"
            bag.warnings.insert(0, f"{path} has no metadata.yaml: read {what}, as `ros2 bag reindex` would.")
            return bag
        raise UnsupportedFormatError(
            f"Folder {path} is no rosbag2 bag (no metadata.yaml, no .mcap or .db3 inside); expected {SUPPORTED}."
        )
    return _open_file(path)


def _any_truncated(files: list[Path]) -> bool:
    """Whether a ``.db3`` of a rosbag2 folder is shorter than its header says (read it alone)."""
    from proprio_logs.ingest.bag.sqlite_recover import truncation

    return any(f.suffix == ".db3" and f.is_file() and truncation(f) for f in files)


def _open_file(path: Path) -> Source:
    try:
        with path.open("rb") as fh:
            head = fh.read(16)
    except OSError as err:
        raise RecordingError(f"Recording {path} cannot be read ({err.strerror}); check its permissions.") from err
    if head.startswith(MCAP_MAGIC):
        return McapSource([path])
    if head.startswith(BAG_MAGIC):
        from proprio_logs.ingest.bag.source import RosbagsSource

        return RosbagsSource(path, format="bag")
    if head.startswith(SQLITE_MAGIC):
        if path.suffix != ".db3":
            raise UnsupportedFormatError(
                f"{path} is an SQLite database but not named .db3; rename it to .db3 if it is a rosbag2 storage file."
            )
        from proprio_logs.ingest.bag.source import RosbagsSource

        return RosbagsSource(path, format="rosbag2")
    if not head:
        raise RecordingError(f"{path} is empty (0 bytes); expected {SUPPORTED}.")
    raise UnsupportedFormatError(f"{path} is not a recording proprio-logs reads; expected {SUPPORTED}.")
