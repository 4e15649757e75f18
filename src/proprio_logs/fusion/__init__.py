"""Fusion: per-sensor preprocessing, one equidistant grid (batch and streaming, the same
numbers), per-step labels, Parquet I/O and training windows.

Front doors: `fuse` (a whole `Recording` -> `FusedFrame`) and `StreamingFuser` (readings one
at a time -> `FusedRow`s).
"""

from proprio_logs.fusion.frame import fuse, nominal_periods
from proprio_logs.fusion.frame_io import read_frame, read_frames, write_frame, write_frames
from proprio_logs.fusion.streaming import FusedRow, StreamingFuser, fuse_streaming

__all__ = [
    "FusedRow",
    "StreamingFuser",
    "fuse",
    "fuse_streaming",
    "nominal_periods",
    "read_frame",
    "read_frames",
    "write_frame",
    "write_frames",
]
