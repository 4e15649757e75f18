"""The labelled copy of a recording in any container: which writer makes ``dst`` from ``src``.

Outputs: ``.mcap`` from any input (an MCAP keeps its profile and encoding; a ``.bag`` becomes
ROS 1 MCAP, a rosbag2 bag ROS 2 MCAP), ``.bag`` from a ``.bag``, and a rosbag2 folder (a path
without extension) from a rosbag2 bag. Converting between ROS 1 and ROS 2 would change every
message's bytes, so it is refused rather than done halfway.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from proprio_logs._io import is_rosbag2
from proprio_logs.errors import OutputError
from proprio_logs.export.bag_annotate import copy_bag_with_predictions, is_rosbag1, is_rosbag2_input
from proprio_logs.export.mcap_annotate import copy_with_predictions
from proprio_logs.ingest.formats import sniff
from proprio_logs.types import Deviation, Predictions

__all__ = ["annotated_kind", "check_annotated", "write_annotated"]


def annotated_kind(dst: Path) -> str | None:
    """``"mcap"``, ``"bag"`` or ``"rosbag2"`` for a labelled-copy output path; None for a table
    (or anything else). A rosbag2 output is a path without extension or an existing rosbag2 folder."""
    dst = Path(dst)
    suffix = dst.suffix.lower()
    if suffix in (".mcap", ".bag"):
        return suffix[1:]
    if is_rosbag2(dst) or (not suffix and not dst.exists()):
        return "rosbag2"
    return None


def check_annotated(src: Path, dst: Path) -> str:
    """The kind of copy (`annotated_kind`) ``dst`` is, if ``src`` can be copied to it.

    Raises `OutputError` naming the outputs ``src`` supports otherwise.
    """
    src, dst = Path(src), Path(dst)
    kind = annotated_kind(dst)
    ok: tuple[str, ...]
    if sniff(src) == "mcap":
        fmt, ok = "an MCAP file", ("mcap",)
    elif is_rosbag1(src):
        fmt, ok = "a ROS 1 bag", ("mcap", "bag")
    elif is_rosbag2_input(src):
        fmt, ok = "a rosbag2 bag", ("mcap", "rosbag2")
    else:
        fmt, ok = "no MCAP file or ROS bag", ()
    if kind not in ok:
        names = {"mcap": ".mcap", "bag": ".bag", "rosbag2": "a rosbag2 folder (a path without extension)"}
        choices = ", ".join([*(names[k] for k in ok), ".parquet", ".csv"])
        raise OutputError(
            f"Cannot write {dst} as a labelled copy of {src}, which is {fmt}; its labels can be written as "
            f"{choices}. Choose one of those for the output.",
            param="output",
        )
    assert kind is not None  # in ok
    return kind


def write_annotated(
    src: Path,
    dst: Path,
    predictions: Predictions,
    deviations: Sequence[Deviation] | None = None,
    *,
    force: bool = False,
) -> Path:
    """Copy ``src`` to ``dst`` with the activity channels added (see `activity_channels`);
    ``deviations`` None leaves out the deviation channel. Returns ``dst``.

    Raises `OutputError` (see `check_annotated`, and the writers' output checks) and
    `RecordingError` for an unreadable input.
    """
    src, dst = Path(src), Path(dst)
    kind = check_annotated(src, dst)
    if kind == "mcap" and sniff(src) == "mcap":
        return copy_with_predictions(src, dst, predictions, deviations, force=force)
    return copy_bag_with_predictions(src, dst, predictions, deviations, as_mcap=kind == "mcap", force=force)
