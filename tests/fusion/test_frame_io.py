"""Parquet round trips keep every FusedFrame field."""

from __future__ import annotations

import numpy as np
import polars as pl
import pyarrow.parquet as pq
import pytest

from proprio_logs.errors import FusionError
from proprio_logs.fusion import fuse, read_frame, read_frames, write_frame, write_frames
from proprio_logs.profiles import load_profile

from .synth import pepper_like, script_annotations


@pytest.fixture(scope="module")
def frames():
    p = load_profile("pepper")
    return [fuse(pepper_like(p, 12.0, seed=s, gaps={"imu": [(3.0, 5.0)]}, annotations=script_annotations(12.0)), p)
            for s in (1, 2)]


def test_single_frame_round_trip(tmp_path, frames) -> None:
    f = frames[0]
    out = tmp_path / "a.parquet"
    write_frame(f, out)
    g = read_frame(out)
    assert g.df.equals(f.df) and g.df.schema == f.df.schema
    for k in ("attributes", "rate_hz", "profile_name", "profile_hash", "source", "warnings", "lag_s"):
        assert getattr(g, k) == getattr(f, k), k
    assert g.warnings and g.lag_s is not None
    assert [p.name for p in tmp_path.iterdir()] == ["a.parquet"]  # no temp file left behind
    # readable by any Parquet reader
    assert pq.read_table(out).num_rows == len(f)


def test_multi_frame_file_has_a_recording_column(tmp_path, frames) -> None:
    out = tmp_path / "all.parquet"
    src = [f.source for f in frames]
    frames2 = [frames[0], type(frames[1])(**{**frames[1].__dict__, "source": "other.mcap"})]
    write_frames(frames2, out)
    df = pl.read_parquet(out)
    assert df.columns[0] == "recording" and df["recording"].unique(maintain_order=True).to_list() == [src[0], "other.mcap"]
    back = read_frames(out)
    assert [b.source for b in back] == [src[0], "other.mcap"]
    assert back[1].df.equals(frames[1].df)
    with pytest.raises(FusionError, match=r"holds 2 recordings \(a 'recording' column\); read it with read_frames\(\)"):
        read_frame(out)
    with pytest.raises(FusionError, match=r"appear more than once; give each recording once"):
        write_frames([frames[0], frames[0]], tmp_path / "dup.parquet")


def test_read_errors(tmp_path) -> None:
    with pytest.raises(FusionError, match=r"does not exist"):
        read_frame(tmp_path / "none.parquet")
    bad = tmp_path / "bad.parquet"
    bad.write_text("not parquet")
    with pytest.raises(FusionError, match=r"is not a Parquet file"):
        read_frame(bad)
    plain = tmp_path / "plain.parquet"
    pl.DataFrame({"t_ns": np.arange(3)}).write_parquet(plain)
    with pytest.raises(FusionError, match=r"has no fused-frame metadata; it was not written by `proprio-logs fuse`"):
        read_frame(plain)
