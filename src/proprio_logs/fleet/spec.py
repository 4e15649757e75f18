"""What passes between the fleet's driver and its workers: picklable, frozen dataclasses."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any


class Command(str, Enum):
    """The per-recording work a fleet job does."""

    LABEL = "label"
    DIFF = "diff-control"
    EVALUATE = "evaluate"


class Status(str, Enum):
    OK = "ok"
    ERROR = "error"
    SKIPPED = "skipped"
    CANCELLED = "cancelled"
    """Not run: the job was interrupted (Ctrl-C, SIGTERM) first; the same job again runs it."""


def _sha256(path: Path) -> str:
    """A body model by its bytes: parts checked with another model are not reused."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class JobSpec:
    """The options every recording of one job shares.

    ``model``: a model file, or None for the shipped default of each recording's profile.
    ``profile``: a name, a TOML path or a `Profile` (None: the model's, or the matching shipped one).
    ``out``: the dataset folder, None when the driver keeps the results in memory (evaluate).
    ``body``: a body model file for diff-control's check instead of the profile's shipped one.
    """

    command: Command
    model: Path | None = None
    profile: Any = None
    online: bool = False
    time_source: str | None = None
    physical: bool = True
    min_duration_s: float = 0.5
    out: Path | None = None
    body: Path | None = None

    def options(self) -> dict[str, Any]:
        """The options that change a part's content: a part made with others is not reused."""
        prof = self.profile
        return {
            "command": self.command.value,
            "profile": getattr(prof, "hash", None) or (None if prof is None else str(prof)),
            "online": self.online,
            "time_source": self.time_source,
            "physical": self.physical,
            "min_duration_s": self.min_duration_s,
            "body": None if self.body is None else _sha256(self.body),
        }


@dataclass(frozen=True)
class RecordingInput:
    """One recording of the job: where it is (absolute), its dataset id, its size/mtime
    fingerprint, and why it could not be searched (`proprio_logs.fleet.inputs.Found.problem`)."""

    path: Path
    id: str
    size: int
    mtime_ns: int
    problem: str | None = None


@dataclass(frozen=True)
class JobResult:
    """What a worker reports for one recording (a summary row plus bookkeeping).

    ``table``: the rows of the part, for the driver (evaluate: predictions with ``near_transition``
    to pool; diff-control: the deviations); None for label, whose parts stay on disk.
    ``worker``/``model_loads``: the worker process's pid and how many models it has loaded so far
    (one per model file: the per-process cache).
    """

    recording: str
    path: str
    status: Status
    error: str | None = None
    error_param: str | None = None
    """The parameter the error names (`ProprioLogsError.param`), for the CLI to say as its flag."""
    steps: int | None = None
    agreement: float | None = None
    deviations: int | None = None
    duration_s: float | None = None
    model: str | None = None
    messages: int = 0
    warnings: tuple[str, ...] = ()
    worker: int | None = None
    model_loads: int = 0
    table: Any = field(default=None, repr=False)

    def row(self) -> dict[str, Any]:
        """The summary row (`proprio_logs.fleet.dataset.SUMMARY_SCHEMA`)."""
        return {
            "recording": self.recording,
            "path": self.path,
            "status": self.status.value,
            "error": self.error,
            "steps": self.steps,
            "agreement": self.agreement,
            "deviations": self.deviations,
            "duration_s": self.duration_s,
            "model": self.model,
            "warnings": list(self.warnings),
        }
