"""One model per worker process: loaded on first use, kept for every later recording.

Module state on purpose: a `ProcessPoolExecutor` worker and a Ray worker process each import
this module once and run many recordings, so each loads an ONNX model (an onnxruntime session)
once per model file rather than once per recording.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

from proprio_logs import api
from proprio_logs.fleet.spec import JobSpec

_models: dict[tuple[str, str], tuple[Any, Any, str]] = {}
_resolved: dict[tuple[str, str, bool], tuple[Path, Any]] = {}
_hashes: dict[str, str] = {}


def file_sha256(path: Path) -> str:
    """Hex sha256 of a model file's bytes (cached per resolved path and mtime in this process)."""
    st = os.stat(path)
    key = f"{os.path.realpath(path)}:{st.st_size}:{st.st_mtime_ns}"
    if key not in _hashes:
        _hashes[key] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return _hashes[key]


def loads() -> int:
    """How many models this process has loaded (one per model file and profile)."""
    return len(_models)


def _profile_key(profile: Any) -> str:
    return getattr(profile, "hash", None) or str(profile)


def model_for(recording: Path, spec: JobSpec) -> tuple[Any, Any, str]:
    """``(OnnxModel, Profile, model sha256)`` to label ``recording`` with under ``spec``.

    With ``spec.model`` the choice does not depend on the recording and is resolved once; without,
    each recording's profile picks the shipped default (`resolve_model` inspects the file only).
    """
    if spec.model is not None:
        key = (str(spec.model), _profile_key(spec.profile), spec.online)
        if key not in _resolved:
            _resolved[key] = api.resolve_model(recording, model=spec.model, profile=spec.profile, online=spec.online)
        path, prof = _resolved[key]
    else:
        path, prof = api.resolve_model(recording, profile=spec.profile, online=spec.online)
    mkey = (os.path.realpath(path), prof.hash)
    if mkey not in _models:
        _models[mkey] = (api.load_model(path, prof), prof, file_sha256(Path(path)))
    return _models[mkey]
