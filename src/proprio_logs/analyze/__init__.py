"""analyze: what the body did (``label``) and where it disagreed with the control (``diff-control``).

Front doors: `label_recording` (recording -> `LabelResult` with per-step `Predictions`),
`find_deviations` (`Predictions` -> `Deviation` segments), `diff_control` (both, plus the
physical cross-check of a wheeled base), `drop_deviations` (training hygiene).
"""

from proprio_logs.analyze.control import ClassifierHealth, DiffResult, classifier_health, diff_control
from proprio_logs.analyze.deviations import (
    KINDS,
    deviation_mask,
    drop_deviations,
    find_deviations,
    merge_deviations,
)
from proprio_logs.analyze.label import LabelResult, LabelSummary, label_recording, summarize
from proprio_logs.analyze.physical import physical_deviations

__all__ = [
    "KINDS",
    "ClassifierHealth",
    "DiffResult",
    "LabelResult",
    "LabelSummary",
    "classifier_health",
    "deviation_mask",
    "diff_control",
    "drop_deviations",
    "find_deviations",
    "label_recording",
    "merge_deviations",
    "physical_deviations",
    "summarize",
]
