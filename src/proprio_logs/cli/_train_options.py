"""The options only ``train`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

Recs = Annotated[
    list[Path] | None,
    typer.Argument(
        help="Recordings (.mcap, .bag, rosbag2 dir), fused .parquet frames, folders searched for recordings, or globs.",
        show_default=False,
    ),
]
TrainProfileOpt = Annotated[str, typer.Option("--profile", "-p", help="Profile name or TOML path.")]
ModelOutputOpt = Annotated[Path, typer.Option("-o", "--output", help="Model file to write (.onnx).", dir_okay=False)]
SensorsOpt = Annotated[
    str | None,
    typer.Option(help="Comma-separated sensor groups (joint,imu,current, or IMU parts); default all."),
]
TrimOpt = Annotated[
    float,
    typer.Option(help="Exclude training steps within this many seconds of a label change (0: keep all)."),
]
ValOpt = Annotated[
    list[Path] | None,
    typer.Option("--val", help="Validation recordings, folders or globs (early stopping); repeatable."),
]
SeedOpt = Annotated[int, typer.Option(help="Random seed (reproducible on one machine).")]
EpochsOpt = Annotated[int | None, typer.Option(help="Epochs (default: the model kind's, 20 for lstm-ref, 30 for tcn).")]
WindowOpt = Annotated[
    int | None,
    typer.Option(
        "--window",
        help="Grid steps per input (odd for tcn/tcn-causal); default: --window-s at the profile's rate.",
    ),
]
WindowSOpt = Annotated[
    float | None,
    typer.Option(
        "--window-s",
        help="Seconds per input, made the nearest odd number of grid steps (5 to 255); default: the kind's, "
        "3.1 s for tcn and tcn-causal, 0.5 s for lstm-ref (31 and 5 steps at 10 Hz).",
        show_default=False,
    ),
]


class ClassWeights(str, Enum):
    """`proprio_logs.learn.train.class_weights` modes."""

    auto = "auto"
    on = "on"
    off = "off"


ClassWeightsOpt = Annotated[
    ClassWeights,
    typer.Option(
        "--class-weights",
        help="Weight the loss by inverse class frequency (square root, at most 10x): auto (when the largest class "
        "has over 4x the windows of the smallest), on or off.",
    ),
]
HoldoutOpt = Annotated[
    float,
    typer.Option(
        help="Without --val: this share of the recordings (at least one of 3 or more, drawn by --seed, so that every "
        "class two recordings have is in both parts) is held out for validation and early stopping, and a time block "
        "of this share of a recording where a class is in only one (of each, under 3 recordings); 0: train on all, "
        "every epoch."
    ),
]
PatienceOpt = Annotated[
    int,
    typer.Option(
        help="Stop after this many epochs without a validation gain, keeping the best epoch (0: run every epoch).",
        min=0,
    ),
]
ThreadsOpt = Annotated[
    int,
    typer.Option(
        help="torch compute threads (1 is fastest on a shared 2-core machine: tools/bench/bench_train.py).", min=1
    ),
]
