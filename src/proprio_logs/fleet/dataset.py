"""The fleet's output: a Hive-partitioned Parquet dataset, one part per recording, and a summary.

``OUT/recording=<id>/part-0.parquet`` holds one recording's rows plus a ``recording`` column;
its Parquet metadata (key ``proprio_logs.fleet``) records what made it (input path, size and
mtime, model file and sha256, options, summary figures), which is what resuming compares. Every
file is written to a temporary name and renamed, so an interrupted job leaves only complete
parts; a part is written only into a real ``recording=<id>`` folder of ``OUT/``
(`proprio_logs.fleet.outdir`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import polars as pl

from proprio_logs.api import write_table
from proprio_logs.fleet.outdir import (
    DEVIATIONS,
    META_KEY,
    PART,
    SUMMARY,
    make_partition,
    part_path,
    read_part_meta,
)

__all__ = [
    "DEVIATIONS",
    "META_KEY",
    "PART",
    "SUMMARY",
    "SUMMARY_SCHEMA",
    "part_path",
    "read_part_meta",
    "read_parts",
    "read_summary",
    "summary_frame",
    "write_part",
    "write_summary",
]

SUMMARY_SCHEMA: dict[str, Any] = {
    "recording": pl.Utf8,
    "path": pl.Utf8,
    "status": pl.Utf8,
    "error": pl.Utf8,
    "steps": pl.Int64,
    "agreement": pl.Float64,
    "deviations": pl.Int64,
    "duration_s": pl.Float64,
    "model": pl.Utf8,
    "warnings": pl.List(pl.Utf8),
}


def write_part(
    out: Path, recording: str, df: pl.DataFrame, meta: dict[str, Any], extra_metadata: dict[str, str] | None = None
) -> Path:
    """Write one recording's rows (a ``recording`` column added first) atomically."""
    path = make_partition(out, recording) / PART
    df = df.select(pl.lit(recording, pl.Utf8).alias("recording"), pl.all().exclude("recording"))
    return write_table(df, path, metadata={**(extra_metadata or {}), META_KEY: json.dumps(meta)})


def summary_frame(rows: Iterable[dict[str, Any]]) -> pl.DataFrame:
    return pl.DataFrame(list(rows), schema=SUMMARY_SCHEMA)


def write_summary(out: Path, rows: Iterable[dict[str, Any]]) -> pl.DataFrame:
    df = summary_frame(rows)
    write_table(df, Path(out) / SUMMARY)
    return df


def read_summary(out: Path) -> list[dict[str, Any]]:
    """The rows of ``OUT/summary.parquet``; none when it is missing or unreadable."""
    path = Path(out) / SUMMARY
    if not path.is_file():
        return []
    try:
        df = pl.read_parquet(path)
    except (OSError, pl.exceptions.PolarsError):
        return []
    if not set(SUMMARY_SCHEMA) <= set(df.columns):
        return []
    return df.select(list(SUMMARY_SCHEMA)).to_dicts()


def read_parts(out: Path, recordings: Iterable[str]) -> pl.DataFrame | None:
    """The parts of ``recordings`` concatenated in that order (None when there are none)."""
    frames = [pl.read_parquet(part_path(out, r)) for r in recordings]
    frames = [f for f in frames if f.width]
    return pl.concat(frames, how="diagonal_relaxed") if frames else None
