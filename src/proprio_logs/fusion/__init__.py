"""Fusion: per-sensor preprocessing, one equidistant grid (batch and streaming, the same
numbers), per-step labels and Parquet I/O (the windows a model reads are `learn.windows`).

Front doors: `fuse` (a whole `Recording` -> `FusedFrame`) and `StreamingFuser` (readings one
at a time -> `FusedRow`s); `fuse_streaming` replays a `Recording` through the latter.

Conventions both paths share (so they agree bit for bit):
- grid ``t_i = t0 + rint(i * 1e9 / rate_hz)`` ns; ``t0`` = first multiple of the rounded grid
  period (from the Unix epoch) at or after the latest first reading; the grid ends before the
  earliest last reading; nothing is extrapolated;
- each sensor's nominal period: ``periods_ns[name]`` when given, else (batch only) the median
  reading interval of its stream (`nominal_periods`); the gap limit is
  ``max_gap_factor * period`` and the IMU low-pass is designed for ``1 / period``.
"""

from proprio_logs.fusion.frame import fuse, nominal_periods
from proprio_logs.fusion.frame_io import read_frame, read_frames, write_frame, write_frames
from proprio_logs.fusion.labels import retrim
from proprio_logs.fusion.streaming import FusedRow, StreamingFuser, fuse_streaming

__all__ = [
    "FusedRow",
    "StreamingFuser",
    "fuse",
    "fuse_streaming",
    "nominal_periods",
    "read_frame",
    "read_frames",
    "retrim",
    "write_frame",
    "write_frames",
]
