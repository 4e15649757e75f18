"""Resuming: which recordings already have a part made from the same input, model and options.

An input's fingerprint is its size and mtime (a rosbag2 folder: its files' total size and
latest mtime); the model's is its file's sha256. Any difference, or a part that cannot be read,
means the recording is done again.
"""

from __future__ import annotations

import os
from pathlib import Path

from proprio_logs.api import default_model_path
from proprio_logs.fleet.cache import file_sha256
from proprio_logs.fleet.dataset import part_path, read_part_meta
from proprio_logs.fleet.spec import JobResult, JobSpec, RecordingInput, Status


def fingerprint(path: Path) -> tuple[int, int]:
    """``(size, mtime_ns)`` of a file, or summed sizes and latest mtime of a folder's files;
    ``(-1, -1)`` for a path that cannot be read (it fails as its own recording later)."""
    try:
        if not os.path.isdir(path):
            st = os.stat(path)
            return st.st_size, st.st_mtime_ns
        size, mtime = 0, os.stat(path).st_mtime_ns
        for root, _, files in os.walk(path):
            for f in files:
                st = os.stat(os.path.join(root, f))
                size, mtime = size + st.st_size, max(mtime, st.st_mtime_ns)
        return size, mtime
    except OSError:
        return -1, -1


def _expected_model(spec: JobSpec, profile: str) -> Path | None:
    """The model a rerun would use for a recording of ``profile``: ``spec.model`` or the shipped default."""
    if spec.model is not None:
        return Path(spec.model)
    return default_model_path(profile, "causal" if spec.online else "default")


def reusable(spec: JobSpec, rec: RecordingInput) -> JobResult | None:
    """A ``skipped`` result carrying the existing part's figures, or None to redo the recording
    (also where the part or the model cannot be looked at: the worker then says why)."""
    try:
        return _reusable(spec, rec)
    except OSError:
        return None


def _reusable(spec: JobSpec, rec: RecordingInput) -> JobResult | None:
    if spec.out is None or rec.size < 0:
        return None
    meta = read_part_meta(part_path(spec.out, rec.id))
    if meta is None or (meta.get("size"), meta.get("mtime_ns")) != (rec.size, rec.mtime_ns):
        return None
    if meta.get("options") != spec.options():
        return None
    model = _expected_model(spec, str(meta.get("profile")))
    if model is None or not model.is_file() or os.path.realpath(model) != meta.get("model_path"):
        return None
    if file_sha256(model) != meta.get("model_sha256"):
        return None
    fig = meta.get("figures", {})
    return JobResult(
        rec.id,
        str(rec.path),
        Status.SKIPPED,
        steps=fig.get("steps"),
        agreement=fig.get("agreement"),
        deviations=fig.get("deviations"),
        duration_s=fig.get("duration_s"),
        model=fig.get("model"),
        warnings=tuple(meta.get("warnings", ())),
    )
