"""Which reader a path needs: sniffed from its content and layout, not trusted from its name."""

from __future__ import annotations

from pathlib import Path

from proprio_logs.errors import RecordingError, UnsupportedFormatError
from proprio_logs.ingest.mcap_source import MAGIC as MCAP_MAGIC
from proprio_logs.ingest.mcap_source import McapSource
from proprio_logs.ingest.source import Source

BAG_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
SUPPORTED = "an MCAP file (.mcap), a ROS 1 bag (.bag), a rosbag2 folder or a lone rosbag2 .db3"


def _rosbag2_storage(folder: Path) -> tuple[str, list[Path]]:
    """Storage identifier and files of a rosbag2 folder, from its metadata.yaml."""
    from ruamel.yaml import YAML, YAMLError

    meta = folder / "metadata.yaml"
    try:
        info = YAML(typ="safe").load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        storage = str(info.get("storage_identifier", ""))
        files = [folder / str(f) for f in info.get("relative_file_paths", [])]
        compression = str(info.get("compression_mode", "") or "")
    except (OSError, YAMLError, KeyError, TypeError, AttributeError) as err:
        raise RecordingError(f"{meta} is not valid rosbag2 metadata ({err}).") from err
    if compression:
        storage = storage + "+compressed"
    return storage, files


def open_source(path: Path | str) -> Source:
    """Open any supported recording as a `Source` (caller closes it)."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"Recording {path} does not exist; check the path.")
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            storage, files = _rosbag2_storage(path)
            if storage == "mcap" and files and all(f.is_file() for f in files):
                return McapSource(files, format="rosbag2-mcap")
            from proprio_logs.ingest.rosbags_source import RosbagsSource

            return RosbagsSource(path, format="rosbag2" if storage.startswith("sqlite3") else "rosbag2-mcap")
        mcaps = sorted(path.glob("*.mcap"))
        if mcaps:
            src = McapSource(mcaps, format="rosbag2-mcap")
            if len(mcaps) > 1:
                src.warnings.append(
                    f"{path} has no metadata.yaml: read its {len(mcaps)} .mcap files as one recording."
                )
            return src
        dbs = sorted(path.glob("*.db3"))
        if len(dbs) == 1:
            return _open_file(dbs[0])
        raise UnsupportedFormatError(
            f"Folder {path} is no rosbag2 bag (no metadata.yaml, no .mcap or single .db3 inside); "
            f"expected {SUPPORTED}."
        )
    return _open_file(path)


def _open_file(path: Path) -> Source:
    with path.open("rb") as fh:
        head = fh.read(16)
    if head.startswith(MCAP_MAGIC):
        return McapSource([path])
    if head.startswith(BAG_MAGIC):
        from proprio_logs.ingest.rosbags_source import RosbagsSource

        return RosbagsSource(path, format="bag")
    if head.startswith(SQLITE_MAGIC):
        if path.suffix != ".db3":
            raise UnsupportedFormatError(
                f"{path} is an SQLite database but not named .db3; rename it to .db3 if it is a rosbag2 storage file."
            )
        from proprio_logs.ingest.rosbags_source import RosbagsSource

        return RosbagsSource(path, format="rosbag2")
    if not head:
        raise RecordingError(f"{path} is empty (0 bytes); expected {SUPPORTED}.")
    raise UnsupportedFormatError(f"{path} is not a recording proprio-logs reads; expected {SUPPORTED}.")
