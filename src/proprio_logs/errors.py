"""One error tree for everything a user can cause.

The CLI prints a `ProprioLogsError` as one line on stderr and exits 2; anything else is a bug.
Messages are sentences that say what is wrong, where, and what to do about it.
"""

from __future__ import annotations


class ProprioLogsError(Exception):
    """Root of every error a user can cause (bad file, bad profile, missing topic, ...).

    ``param`` names the function parameter at fault (``"window"``, ``"kind"``), where there is
    one; the message then says it by that name, and the CLI replaces the name with its flag.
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
