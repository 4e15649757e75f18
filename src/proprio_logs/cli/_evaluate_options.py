"""The options only ``evaluate`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

ModelArg = Annotated[Path, typer.Argument(help="Model file (.onnx) written by 'proprio-logs train'.", dir_okay=False)]
EvalRecordingsArg = Annotated[
    list[Path] | None,
    typer.Argument(
        help="Recordings (.mcap, .bag, rosbag2 dir), fused .parquet frames, folders searched for recordings, or globs.",
        show_default=False,
    ),
]
EvalJsonOpt = Annotated[
    bool,
    typer.Option(
        "--json",
        help="Print the numbers as one JSON object on stdout (model, metadata, evaluation, ablation, compare).",
    ),
]
PlotsOpt = Annotated[Path | None, typer.Option(help="Write confusion-matrix PNGs into this folder.")]
PredictionsOpt = Annotated[
    Path | None, typer.Option(help="Write each recording's predictions (.parquet) into this folder.")
]
AblationOpt = Annotated[
    bool, typer.Option(help="Train per sensor group and IMU part on --train and compare (the method's study).")
]
TrainRecsOpt = Annotated[
    list[Path] | None, typer.Option("--train", help="Training recordings for --ablation; repeatable.")
]
SeedOpt = Annotated[int, typer.Option(help="Seed for --ablation training.")]
EpochsOpt = Annotated[int | None, typer.Option(help="Epochs for --ablation training (default: the model kind's).")]
EvalProfileOpt = Annotated[
    str | None,
    typer.Option(
        "--profile",
        "-p",
        help="Profile name or .toml (default: the one the model carries); must be the one it was trained with.",
    ),
]
EvalOutputOpt = Annotated[
    str | None,
    typer.Option(
        "-o",
        "--output",
        help="A folder for the dataset of predictions: OUT/recording=<id>/part-0.parquet + OUT/summary.parquet; "
        "resumable.",
    ),
]
EvalForceOpt = Annotated[
    bool,
    typer.Option("--force", help="Replace existing outputs (with -o: redo recordings whose part is unchanged)."),
]
EarlyOpt = Annotated[
    bool,
    typer.Option(
        "--early",
        help="Accuracy against readings since each segment began (segment models) or since the command changed "
        "(per-step models); --plots writes its PNG.",
    ),
]
CompareOpt = Annotated[
    list[Path] | None,
    typer.Option(
        "--compare",
        help="Another model of the same profile (another kind, window or inputs) to score beside it, every model "
        "on the steps all of them cover; repeatable (in this process: not with -o/--workers/--ray).",
        dir_okay=False,
    ),
]
