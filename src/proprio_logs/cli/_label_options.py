"""The options only ``label`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from typing import Annotated

import typer

OUTPUT_HELP = (
    "A folder (ending in '/', an existing folder, or with several inputs): the dataset OUT/recording=<id>/part-0.parquet "
    "+ OUT/summary.parquet, resumable. Or one output .parquet, .csv, or a copy of the input with "
    "/activity/{predicted,probabilities,deviation}: .mcap, .bag (from a .bag), a rosbag2 folder (from rosbag2; a path "
    "without extension). Default <rec>.labels.parquet beside each input."
)

LabelOutputOpt = Annotated[str | None, typer.Option("-o", "--output", help=OUTPUT_HELP)]
OnlineOpt = Annotated[
    bool,
    typer.Option(
        "--online",
        help="Run the streaming path (synchroniser + causal model, step by step) and report per-step latency.",
    ),
]
PhysicalOpt = Annotated[
    bool,
    typer.Option(
        "--physical/--no-physical",
        help="Report where wheel odometry and the IMU show the body doing other than commanded (wheeled robots).",
    ),
]
FollowOpt = Annotated[
    bool,
    typer.Option(
        "--follow",
        help="The MCAP is still being written (a robot still recording): read it as it grows, like tail -f, until its "
        "writer closes it, --idle seconds without growth, or Ctrl-C; then label what arrived and write the outputs.",
    ),
]
IdleOpt = Annotated[
    float | None,
    typer.Option("--idle", min=0.1, help="With --follow: stop after this many seconds without new data."),
]
