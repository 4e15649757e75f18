"""analyze: what the body did (``label``) and where it disagreed with the control (``diff-control``).

Steps: `label_recording` (a read `Recording` and a loaded model -> `LabelResult` with per-step
`Predictions`), `find_deviations` (`Predictions` -> `Deviation` segments), `label_checked` and
`diff_control` (a `LabelResult` weighed by the physical cross-check of a wheeled base),
`drop_deviations` (training hygiene). Files are opened and models chosen by `proprio_logs.api`.
"""

from proprio_logs.analyze.control import (
    CheckedLabels,
    ClassifierHealth,
    DiffResult,
    classifier_health,
    diff_control,
    label_checked,
)
from proprio_logs.analyze.deviations import (
    deviation_mask,
    drop_deviations,
    find_deviations,
    merge_deviations,
)
from proprio_logs.analyze.kinds import DEVIATION_KINDS
from proprio_logs.analyze.label import LabelResult, LabelSummary, label_recording, summarize
from proprio_logs.analyze.physical import physical_deviations

__all__ = [
    "DEVIATION_KINDS",
    "CheckedLabels",
    "ClassifierHealth",
    "DiffResult",
    "LabelResult",
    "LabelSummary",
    "classifier_health",
    "deviation_mask",
    "diff_control",
    "drop_deviations",
    "find_deviations",
    "label_checked",
    "label_recording",
    "merge_deviations",
    "physical_deviations",
    "summarize",
]
