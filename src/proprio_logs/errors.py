"""One error tree for everything a user can cause.

The CLI prints a `ProprioLogsError` as one line on stderr and exits 2; anything else is a bug.
Messages are sentences that say what is wrong, where, and what to do about it.
"""

from __future__ import annotations


class ProprioLogsError(Exception):
    """Root of every error a user can cause (bad file, bad profile, missing topic, ...).

    ``param`` names the function parameter at fault, where there is one: ``window``, ``kind``,
    ``epochs``, ``sensors``, ``workers``, ``ray`` (a value out of range), ``model`` (the model
    file), ``profile`` (no such profile, or not the recording's or the model's), ``time_source``,
    ``output`` or the caller's name for an output path (exists, is an input, no folder). A
    message about the value starts with that name ("window must be odd"); the CLI replaces it
    with the command's flag ("--window must be odd"), or puts the flag in front ("--profile: No
    profile named 'x' ...").
    """

    def __init__(self, *args: object, param: str | None = None) -> None:
        super().__init__(*args)
        self.param = param


class RecordingError(ProprioLogsError):
    """A recording cannot be opened or decoded (missing, not a recording, corrupt)."""


class UnsupportedFormatError(RecordingError):
    """The file is no recording format proprio-logs reads, or uses an unknown encoding."""


class TopicError(ProprioLogsError):
    """A topic or field the profile needs is absent from the recording."""


class ProfileError(ProprioLogsError):
    """A robot profile is invalid or does not match the recording."""


class FusionError(ProprioLogsError):
    """Streams cannot be fused (no overlap, nothing valid, ...)."""


class ModelError(ProprioLogsError):
    """A model file is invalid or does not match the profile or data."""


class OutputError(ProprioLogsError):
    """An output cannot be written (exists without --force, would overwrite an input, ...)."""


class InputError(ProprioLogsError):
    """A command's inputs name no recording (empty folder, glob matching nothing, unreadable list)."""


class ResourceError(ProprioLogsError):
    """The machine refuses what a command needs: a busy or privileged port, a permission, a full or
    read-only disk. The user's to fix (a write is an `OutputError` naming its output)."""


def one_line(e: BaseException | str) -> str:
    """An error's text on one line, whitespace runs (a third-party message's newlines) collapsed;
    an exception without text is its type's name. The one rule of every place that quotes an
    error: the CLI's error lines, the fleet summary's ``error`` column, warnings that give a reason."""
    text = " ".join(str(e).split())
    return text or (type(e).__name__ if isinstance(e, BaseException) else "")
