"""rosbag2 bags: which reader a folder (or a lone ``.db3``) needs, and which storage files.

A folder's ``metadata.yaml`` names its storage and files: mcap storage is read by the MCAP
reader (`proprio_logs.ingest.mcap`), sqlite3 by rosbags (`RosbagsSource`). A folder without
one is read from its storage files, as ``ros2 bag reindex`` would: its ``.mcap`` files if they
are one bag split by rosbag2's naming (or just one), else its ``.db3`` files. Any folder is
this format's to open: one that is no bag gets the error saying so.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from proprio_logs._io import is_rosbag2
from proprio_logs.errors import RecordingError, UnsupportedFormatError, one_line
from proprio_logs.ingest.bag.sqlite_recover import MAGIC as SQLITE_MAGIC
from proprio_logs.ingest.bag.sqlite_recover import truncation
from proprio_logs.ingest.formats import check_input, supported
from proprio_logs.ingest.mcap.source import McapSource
from proprio_logs.ingest.source import Source

_SPLIT = re.compile(r"^(?P<name>.+)_(?P<k>\d+)\.(?P<ext>mcap|db3)$")


def sniff(path: Path, head: bytes) -> bool:
    """A folder, or a file that is an SQLite database (a lone ``.db3``)."""
    return path.is_dir() or head.startswith(SQLITE_MAGIC)


def open_rosbag2(path: Path) -> Source:
    """The folder's bag, or a lone ``.db3`` (an SQLite file of another name is refused)."""
    from proprio_logs.ingest.bag.source import RosbagsSource

    if path.is_dir():
        return _open_folder(path)
    if path.suffix != ".db3":
        raise UnsupportedFormatError(
            f"{path} is an SQLite database but not named .db3; rename it to .db3 if it is a rosbag2 storage file."
        )
    return RosbagsSource(path, format="rosbag2")


def _storage(folder: Path) -> tuple[str, list[Path]]:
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
        detail = one_line(err)
        raise RecordingError(f"{meta} is not valid rosbag2 metadata ({detail}). {fix}") from err
    if compression:
        storage = storage + "+compressed"
    return storage, files


def split_bag_files(folder: Path | str) -> list[Path] | None:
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


def _open_folder(path: Path) -> Source:
    from proprio_logs.ingest.bag.source import RosbagsSource

    if is_rosbag2(path):
        storage, files = _storage(path)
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
        f"Folder {path} is no rosbag2 bag (no metadata.yaml, no .mcap or .db3 inside); expected {supported()}."
    )


def _any_truncated(files: list[Path]) -> bool:
    """Whether a ``.db3`` of a rosbag2 folder is shorter than its header says (read it alone)."""
    return any(f.suffix == ".db3" and f.is_file() and truncation(f) for f in files)
