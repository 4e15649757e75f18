"""The format registry: which reader a path needs, sniffed from its content and layout, not
trusted from its name.

Each format module registers a `FormatSpec` (`register_format`) when imported: the MCAP reader
(`ingest.mcap`), the ROS bags (`ingest.bag`: ``.bag``, rosbag2). `open_source` asks each in
the order registered whether a path is its, and opens it with the first that says yes; as
rosbags keeps its storage plugins, so a new format is one module and no branch here.

Anything that is no regular file or folder (a named pipe, a socket, a device) is refused before
it is opened: reading a FIFO blocks until someone writes to it, which may be never.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from proprio_logs.errors import RecordingError, UnsupportedFormatError
from proprio_logs.ingest.source import Source

HEAD = 16
"""Bytes of a file's start that sniffing sees (every format's magic fits)."""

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


@dataclass(frozen=True)
class FormatSpec:
    """One recording format. ``sniff(path, head)``: whether ``path`` (a regular file, or a
    folder) is of this format, from ``head``, its first `HEAD` bytes (empty for a folder), and
    its layout; it opens nothing. ``open(path)``: the opened `Source` (the caller closes it), or
    a `RecordingError` saying why this file of the format cannot be read. ``what``: the format
    as error messages list it (``"an MCAP file (.mcap)"``)."""

    name: str
    what: str
    sniff: Callable[[Path, bytes], bool]
    open: Callable[[Path], Source]


FORMATS: dict[str, FormatSpec] = {}
"""The registered formats by name, in the order they are sniffed."""


def register_format(spec: FormatSpec) -> None:
    """Read ``spec``'s files from now on (a later spec of the same name replaces it in place)."""
    FORMATS[spec.name] = spec


def supported() -> str:
    """What proprio-logs reads, for error messages: every registered format's ``what``."""
    return ", ".join(spec.what for spec in FORMATS.values())


def open_source(path: Path | str) -> Source:
    """Open any supported recording as a `Source` (caller closes it, or uses it in ``with``)."""
    path = Path(path)
    check_input(path)
    folder = path.is_dir()
    head = b"" if folder else _head(path)
    spec = _spec(path, head)
    if spec is not None:
        return spec.open(path)
    if folder:
        raise UnsupportedFormatError(f"Folder {path} is no recording proprio-logs reads; expected {supported()}.")
    if not head:
        raise RecordingError(f"{path} is empty (0 bytes); expected {supported()}.")
    raise UnsupportedFormatError(f"{path} is not a recording proprio-logs reads; expected {supported()}.")


def _head(path: Path) -> bytes:
    try:
        with path.open("rb") as fh:
            return fh.read(HEAD)
    except OSError as err:
        raise RecordingError(f"Recording {path} cannot be read ({err.strerror}); check its permissions.") from err


def _spec(path: Path, head: bytes) -> FormatSpec | None:
    return next((spec for spec in FORMATS.values() if spec.sniff(path, head)), None)


def sniff(path: Path | str) -> str | None:
    """The name of the format ``path`` is (as `open_source` would read it), from its first bytes;
    None for a path that is no regular file or folder, or no format's (`OSError` where the file
    cannot be read)."""
    path = Path(path)
    if path.is_dir():
        head = b""
    elif path.is_file():
        with path.open("rb") as fh:
            head = fh.read(HEAD)
    else:
        return None
    spec = _spec(path, head)
    return spec.name if spec is not None else None
