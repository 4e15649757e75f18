"""``label``'s outputs: where each recording's labels go, and writing them as a table or as a
labelled copy of the recording (`proprio_logs.export.annotated`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from proprio_logs._io import output_targets
from proprio_logs.errors import OutputError
from proprio_logs.export.annotated import annotated_kind, check_annotated, write_annotated
from proprio_logs.export.tables import TABLE_SUFFIXES, write_predictions

if TYPE_CHECKING:
    from proprio_logs.analyze.label import LabelResult
    from proprio_logs.types import Deviation

LABELS_SUFFIX = ".labels.parquet"


def check_label_targets(recordings: list[Path], output: Path | None, *, force: bool = False) -> list[Path]:
    """One checked output per recording (`proprio_logs._io.output_targets`, default
    ``<rec>.labels.parquet``), each a table suffix or a copy the input's format allows; before
    any work, so a bad ``output`` costs nothing."""
    if output is not None and not output.is_dir() and annotated_kind(output) is None:
        if output.suffix.lower() not in TABLE_SUFFIXES:
            raise OutputError(
                f"Output {output} has extension {output.suffix or '(none)'!r}; expected .parquet, .csv, .mcap, "
                ".bag or a rosbag2 folder (a path without extension).",
                param="output",
            )
    targets = output_targets(recordings, output, LABELS_SUFFIX, force=force)
    for rec, target in zip(recordings, targets):
        if rec.exists() and annotated_kind(target) is not None:
            check_annotated(rec, target)
    return targets


def write_labelled(
    res: LabelResult, rec: Path, target: Path, deviations: list[Deviation] | None = None, *, force: bool = False
) -> Path:
    """``res`` as a table, or as a labelled copy of ``rec`` carrying ``deviations`` (those
    ``diff-control`` would report, `proprio_logs.analyze.control.CheckedLabels.deviations`; None
    without a commanded activity)."""
    if annotated_kind(target) is None:
        write_predictions(res.predictions, target, inputs=[rec], force=force, t0_ns=res.t0_ns)
        return Path(target)
    return write_annotated(rec, target, res.predictions, deviations, force=force)
