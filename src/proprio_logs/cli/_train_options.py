"""The options only ``train`` has, kept apart so the command reads as its parameter list."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

Recs = Annotated[list[Path], typer.Argument(help="Recordings (.mcap, .bag, rosbag2 dir) or fused .parquet frames.")]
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
ValOpt = Annotated[list[Path] | None, typer.Option("--val", help="Validation recordings (early stopping); repeatable.")]
SeedOpt = Annotated[int, typer.Option(help="Random seed (reproducible on one machine).")]
EpochsOpt = Annotated[int | None, typer.Option(help="Epochs (default: the model kind's, 20 for lstm-ref, 30 for tcn).")]
WindowOpt = Annotated[
    int | None,
    typer.Option(
        "--window",
        help="Grid steps per input (default: the kind's, 5 for lstm-ref, 31 for tcn; odd for tcn/tcn-causal).",
    ),
]
HoldoutOpt = Annotated[
    float,
    typer.Option(
        help="Without --val: this share of the recordings (at least one of 3 or more, drawn by --seed) is held out "
        "for validation and early stopping; 0: train on all, every epoch."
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
