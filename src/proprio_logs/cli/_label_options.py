"""The options only ``label`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from typing import Annotated

import typer

from proprio_logs.cli._fleet import DATASET_HELP

OUTPUTS_HELP = """\b
Outputs (-o), by the path given:
  .parquet, .csv    the per-step labels (default: <rec>.labels.parquet beside
                    each input; columns: docs/outputs.md)
  .mcap, .bag, a rosbag2 folder (a path without extension)
                    a copy of the recording in its own format, with
                    /activity/predicted, /activity/probabilities and
                    /activity/deviation added
  OUT/              a folder (ending in '/', an existing folder, or with
                    several inputs): the resumable dataset
                    OUT/recording=<id>/part-0.parquet and OUT/summary.parquet"""

LabelOutputOpt = Annotated[
    str | None, typer.Option("-o", "--output", metavar="PATH", help="Output file, labelled copy or OUT/ (see above).")
]
OnlineOpt = Annotated[
    bool,
    typer.Option(
        "--online",
        help="Label step by step as online (causal model); report the latency.",
    ),
]
PhysicalOpt = Annotated[
    bool,
    typer.Option(
        "--physical/--no-physical",
        help="Check wheel odometry against the IMU (wheeled robots).",
    ),
]
FollowOpt = Annotated[
    bool,
    typer.Option(
        "--follow",
        help="Read an MCAP still being written, as it grows (see above).",
    ),
]
IdleOpt = Annotated[
    float | None,
    typer.Option("--idle", min=0.1, metavar="SECONDS", help="With --follow: stop after this long without new data."),
]

LABEL_HELP = f"""Label every grid step with the activity the body performed.

Per recording: the time per activity and the agreement with the commanded
activity; on a wheeled base, where wheel odometry and the IMU show the body
doing other than commanded (--no-physical skips that check).

{OUTPUTS_HELP}

--follow reads an MCAP that is still being written (a robot still recording)
as it grows, like tail -f, until its writer closes it, --idle seconds pass
without growth, or Ctrl-C; then it labels what arrived and writes the outputs.

--segments labels each annotated segment as a whole with a segment model (-m,
trained with train --kind lda-prefix or another segment kind): its predicted
and annotated class, and after how many readings the decision held. It writes
<rec>.segments.parquet (or -o .parquet/.csv) instead of the per-step labels.

{DATASET_HELP}

--json prints per recording the time per activity, agreement, body check and
output as one object (a list of them for several; a failed one is
{{"recording", "error"}}); with -o OUT/, the summary rows; with --segments, the
segments."""
