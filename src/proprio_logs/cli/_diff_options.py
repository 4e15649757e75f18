"""The options only ``diff-control`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

MinDurationOpt = Annotated[
    float, typer.Option("--min-duration", help="Shortest reported disagreement, seconds.", min=0.0)
]
JsonFileOpt = Annotated[
    Path | None,
    typer.Option("--json-file", help="Write the deviations as a JSON file (what --json prints).", dir_okay=False),
]
CsvOpt = Annotated[Path | None, typer.Option("--csv", help="Write the deviations as a CSV file.", dir_okay=False)]
CleanOpt = Annotated[
    Path | None,
    typer.Option(
        "--clean",
        help="Write the fused frame(s) with deviating steps marked invalid and unannotated (.parquet; a folder for "
        "several recordings), for training.",
    ),
]
CheckPhysicalOpt = Annotated[
    bool,
    typer.Option(
        "--physical/--no-physical",
        help="Add the physical cross-check (wheel odometry vs IMU vs command) where the robot has wheels.",
    ),
]
DatasetOutputOpt = Annotated[
    str | None,
    typer.Option(
        "-o",
        "--output",
        help="A folder for the dataset: OUT/recording=<id>/part-0.parquet per recording, OUT/deviations.parquet (all, "
        "with a recording column), OUT/summary.parquet; resumable.",
    ),
]
