"""One rule for every command's outputs: the extension decides the format, or the path is
refused before any work (`check_suffix`, in the words ``label`` uses); a path ending in ``/``,
an existing folder, or several inputs, means a folder (`wants_folder`), made if it is missing."""

from __future__ import annotations

import os
from pathlib import Path

from proprio_logs.errors import OutputError


def _alternatives(expected: tuple[str, ...]) -> str:
    return expected[0] if len(expected) == 1 else ", ".join(expected[:-1]) + " or " + expected[-1]


def check_suffix(path: Path | str, expected: tuple[str, ...], *, param: str = "output", why: str = "") -> Path:
    """``path`` if its extension is one of ``expected`` (``.parquet``; ``no extension ...``
    allows none; any other entry, such as ``a folder``, is only said); `OutputError` otherwise."""
    path = Path(path)
    allowed = {e for e in expected if e.startswith(".")} | {"" for e in expected if e.startswith("no extension")}
    if path.suffix.lower() in allowed:
        return path
    raise OutputError(
        f"Output {path} has extension {path.suffix or '(none)'!r}; expected {_alternatives(expected)}"
        f"{' (' + why + ')' if why else ''}.",
        param=param,
    )


def wants_folder(out_arg: str | None, n_inputs: int, *, instead: str = "") -> bool:
    """``-o`` names a folder: it ends with ``/``, is an existing folder (not a rosbag2 bag), or
    there are several inputs (the rule of ``label``'s dataset). Several inputs and a new path
    with a file's extension (``x.parquet``) are an `OutputError`, not a folder of that name
    (``instead``: the command's other way, said in the message)."""
    if out_arg is None:
        return False
    ends = out_arg.endswith(("/", os.sep))
    bag = os.path.isfile(os.path.join(out_arg, "metadata.yaml"))
    if ends or (os.path.isdir(out_arg) and not bag):
        return True
    if n_inputs > 1 and Path(out_arg).suffix and not os.path.lexists(out_arg):
        raise OutputError(
            f"With {n_inputs} recordings the output is a folder, and {out_arg} names a file; end -o with '/' "
            f"for a folder of outputs ({out_arg}/){', or ' + instead if instead else ''}.",
            param="output",
        )
    return n_inputs > 1


def make_folder(out_arg: str, param: str = "output") -> Path:
    """The output folder ``out_arg``, made if missing (its parent must exist); `OutputError` if it
    is a file or cannot be made."""
    folder = Path(out_arg)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"Output {folder} is a file; several outputs need a folder (end -o with '/').", param=param)
    if not folder.parent.is_dir():
        raise OutputError(f"Folder {folder.parent} of output {folder}/ does not exist.", param=param)
    try:
        folder.mkdir(exist_ok=True)
    except OSError as e:
        raise OutputError(f"Cannot make the output folder {folder} ({e.strerror}).", param=param) from e
    return folder
