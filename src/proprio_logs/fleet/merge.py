"""What the summary keeps across jobs on one ``OUT/``, so that it and the parts always agree.

After each job the summary has one row per input of the job and per recording kept from earlier
jobs, and every part has its row (``ok`` or ``skipped``); nothing else:

- this job's inputs: their results. An input that now fails loses its earlier part (it no
  longer describes the file, and the job could not redo it).
- earlier jobs' recordings not given this time: kept as they were while their input exists, so
  jobs over different inputs add up. When the input is gone, or this job names the same file
  under another id (another root: it would count twice), the part is removed and the row dropped;
  so is the error row of a folder that could not be searched and holds this job's inputs now.
- a part without a row (a killed job's): a row from the part's own metadata.
- an input an interrupted job did not finish: its earlier row where it has one (its part, if
  any, stays as it was), else a ``cancelled`` row, kept like an error row until it is run.

A removed part is said (`Removed`, the CLI prints it on stderr) rather than kept as ``stale``,
so that the README's query over ``recording=*/*.parquet`` needs no join with the summary to be
true. Only our part files are ever deleted (`proprio_logs.fleet.outdir.remove_part`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from proprio_logs.errors import InputError
from proprio_logs.fleet.dataset import read_part_meta, read_summary
from proprio_logs.fleet.outdir import part_path, partition, partition_problem, partitions, remove_part
from proprio_logs.fleet.spec import JobResult, RecordingInput, Status

Row = dict[str, Any]
_WITH_PART = (Status.OK.value, Status.SKIPPED.value)
"""The statuses of a row that has a part (``error`` and ``cancelled`` rows have none)."""


@dataclass(frozen=True)
class Removed:
    """A recording dropped from the dataset: its id, input, why, and whether a part was deleted
    (False: only a summary row was dropped)."""

    recording: str
    path: str | None
    why: str
    part: bool


def _gone(path: str) -> bool:
    """The input no longer exists; one that cannot be looked at (permissions) is still there, and
    so is one named relative to a folder we cannot know (a summary written before paths were
    absolute)."""
    if not os.path.isabs(path):
        return False
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return True
    except OSError:
        return False
    return False


def _meta_row(recording: str, meta: dict[str, Any] | None) -> Row:
    meta = meta or {}
    fig = meta.get("figures", {})
    return {
        "recording": recording,
        "path": meta.get("path"),
        "status": Status.OK.value,
        "error": None,
        **{k: fig.get(k) for k in ("steps", "agreement", "deviations", "duration_s", "model")},
        "warnings": list(meta.get("warnings", ())),
    }


def earlier(out: Path) -> dict[str, Row]:
    """What ``out`` holds from earlier jobs, by id: the summary's rows, and a row from the
    metadata of each part the summary does not know (a partition that is a link is not ours)."""
    rows = {r["recording"]: r for r in read_summary(out)}
    for rid in partitions(out):
        if rid in rows or partition_problem(out, rid) is not None:
            continue
        if os.path.isfile(part_path(out, rid)):
            rows[rid] = _meta_row(rid, read_part_meta(part_path(out, rid)))
        else:  # an empty folder left by a job killed before its first write
            try:
                os.rmdir(partition(out, rid))
            except OSError:
                pass
    return rows


def check_ids(out: Path, recs: Sequence[RecordingInput], before: dict[str, Row]) -> None:
    """`InputError` before any work where an input's id names another input's recording in
    ``out`` (``fleet2/day1.mcap`` where ``fleet1/day1.mcap`` is kept): it would replace it."""
    given = {os.path.realpath(r.path) for r in recs}
    for rec in recs:
        other = (before.get(rec.id) or {}).get("path")
        if other is None or not os.path.isabs(other) or os.path.realpath(other) in given or _gone(other):
            continue
        raise InputError(
            f"Input {rec.path} would be recording={rec.id}, which {out}/ holds for {other}; give their common "
            "folder instead, or write into another folder."
        )


def merge(out: Path, results: Sequence[JobResult], before: dict[str, Row]) -> tuple[list[Row], list[Removed]]:
    """The summary's rows after this job (sorted by id) and what was removed (see module doc)."""
    ids = {r.recording for r in results}
    now = {os.path.realpath(r.path): r.recording for r in results}
    searched = {str(folder) for real in now for folder in Path(real).parents}
    removed = [
        Removed(r.recording, r.path, "its input now fails", True)
        for r in results
        if r.status == Status.ERROR and remove_part(out, r.recording)
    ]
    rows = [before[r.recording] if r.status == Status.CANCELLED and r.recording in before else r.row() for r in results]
    for rid, row in before.items():
        if rid in ids:
            continue
        path = row.get("path")
        real = os.path.realpath(path) if path is not None and os.path.isabs(path) else None
        if path is None:
            why = "its part cannot be read"
        elif real in now:
            why = f"its input is now recording={now[real]}"
        elif _gone(path):
            why = "its input is gone"
        elif real in searched and row.get("status") == Status.ERROR.value:
            why = "its folder was searched this time"
        elif row.get("status") in _WITH_PART and not os.path.isfile(part_path(out, rid)):
            why = "its part is gone"
        else:
            rows.append(row)
            continue
        removed.append(Removed(rid, path, why, remove_part(out, rid)))
    return sorted(rows, key=lambda r: r["recording"]), removed
