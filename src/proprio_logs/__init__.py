"""proprio-logs: what a robot's body actually did, from its own recorded sensors.

Data flows one way: ``ingest`` (file -> Recording) -> ``fusion`` (Recording -> FusedFrame)
-> ``learn`` (FusedFrame -> Predictions) -> ``analyze`` (Predictions -> Deviations) ->
``export`` (.rrd / .parquet / .mcap). ``sim`` writes physics-based recordings.

The front door (`proprio_logs.api`): ``open_recording``, ``fuse``, ``label``, ``diff_control``,
``save_rrd``, ``train``, ``evaluate`` and the types between them, imported on first use so that
``import proprio_logs`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

from proprio_logs.errors import ProprioLogsError

__version__ = "0.1.0"

_API = ("open_recording", "fuse", "label", "diff_control", "save_rrd", "train", "evaluate")
_TYPES = {
    "Recording": "proprio_logs.types",
    "Stream": "proprio_logs.types",
    "Annotations": "proprio_logs.types",
    "FusedFrame": "proprio_logs.types",
    "Predictions": "proprio_logs.types",
    "TimeSource": "proprio_logs.types",
    "Profile": "proprio_logs.profiles",
    "load_profile": "proprio_logs.profiles",
    "Deviation": "proprio_logs.analyze.deviations",
    "LabelResult": "proprio_logs.analyze.label",
    "DiffResult": "proprio_logs.analyze.control",
    "messages": "proprio_logs.ingest",
    "inspect": "proprio_logs.ingest",
}
__all__ = ["ProprioLogsError", "__version__", *_API, *_TYPES]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module("proprio_logs.api"), name)
    if name in _TYPES:
        return getattr(importlib.import_module(_TYPES[name]), name)
    raise AttributeError(f"module 'proprio_logs' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
