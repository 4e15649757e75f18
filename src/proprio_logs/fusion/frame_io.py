"""FusedFrame <-> Parquet, with the frame's fields (attributes, rate, profile, lag, warnings)
in the file's key-value metadata so a read frame is the written one."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

from proprio_logs._io import atomic_path
from proprio_logs.errors import FusionError
from proprio_logs.types import FusedFrame

META_KEY = b"proprio_logs.fused_frame"
MULTI_KEY = b"proprio_logs.fused_frames"
RECORDING_COLUMN = "recording"


def _meta(frame: FusedFrame) -> dict:
    return {
        "attributes": list(frame.attributes),
        "rate_hz": frame.rate_hz,
        "profile_name": frame.profile_name,
        "profile_hash": frame.profile_hash,
        "source": frame.source,
        "warnings": list(frame.warnings),
        "lag_s": frame.lag_s,
    }


def _frame(df: pl.DataFrame, m: dict) -> FusedFrame:
    return FusedFrame(
        df=df,
        attributes=tuple(m["attributes"]),
        rate_hz=float(m["rate_hz"]),
        profile_name=m["profile_name"],
        profile_hash=m["profile_hash"],
        source=m.get("source", ""),
        warnings=tuple(m.get("warnings", ())),
        lag_s=m.get("lag_s"),
    )


def _write(table: pa.Table, key: bytes, meta: object, path: Path) -> None:
    md = dict(table.schema.metadata or {})
    md[key] = json.dumps(meta).encode()
    with atomic_path(Path(path)) as tmp:
        pq.write_table(table.replace_schema_metadata(md), tmp, compression="zstd")


def write_frame(frame: FusedFrame, path: Path | str) -> None:
    """Write one frame to Parquet (atomically: temp file beside ``path``, then rename)."""
    _write(frame.df.to_arrow(), META_KEY, _meta(frame), Path(path))


def write_frames(frames: Sequence[FusedFrame], path: Path | str) -> None:
    """Write several frames into one Parquet file with a leading ``recording`` column
    (each frame's ``source``); the frames must share the attribute list."""
    if not frames:
        raise FusionError("write_frames: no frames to write.")
    attrs = frames[0].attributes
    for f in frames[1:]:
        if f.attributes != attrs:
            raise FusionError(
                f"write_frames: {f.source} has other attributes than {frames[0].source} "
                f"(profiles {f.profile_name!r} and {frames[0].profile_name!r}); write them to separate files."
            )
    sources = [f.source for f in frames]
    dup = sorted({x for x in sources if sources.count(x) > 1})
    if dup:
        raise FusionError(f"write_frames: recordings {dup} appear more than once; give each recording once.")
    df = pl.concat([f.df.select(pl.lit(f.source).alias(RECORDING_COLUMN), pl.all()) for f in frames])
    _write(df.to_arrow(), MULTI_KEY, [_meta(f) for f in frames], Path(path))


def _read(path: Path) -> tuple[pl.DataFrame, dict[bytes, bytes]]:
    if not path.is_file():
        raise FusionError(f"Fused frame file {path} does not exist.")
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as err:
        raise FusionError(f"{path} is not a Parquet file ({err}); give a file written by `proprio-logs fuse`.") from err
    return pl.from_arrow(table), dict(table.schema.metadata or {})  # type: ignore[return-value]


def read_frames(path: Path | str) -> list[FusedFrame]:
    """Every frame in a file from `write_frame` (one) or `write_frames` (one per recording)."""
    path = Path(path)
    df, md = _read(path)
    try:
        if META_KEY in md:
            return [_frame(df, json.loads(md[META_KEY]))]
        if MULTI_KEY in md:
            metas = json.loads(md[MULTI_KEY])
            return [_frame(df.filter(pl.col(RECORDING_COLUMN) == m["source"]).drop(RECORDING_COLUMN), m) for m in metas]
    except (KeyError, TypeError, ValueError) as err:
        raise FusionError(f"{path}: its fused-frame metadata is damaged ({err}); fuse the recording again.") from err
    raise FusionError(
        f"{path} has no fused-frame metadata; it was not written by `proprio-logs fuse` (or write_frame)."
    )


def read_frame(path: Path | str) -> FusedFrame:
    """The frame in a single-recording file from `write_frame`."""
    frames = read_frames(path)
    if len(frames) != 1:
        raise FusionError(f"{path} holds {len(frames)} recordings (a 'recording' column); read it with read_frames().")
    return frames[0]
