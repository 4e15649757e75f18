"""``--time-source`` reaches the reader: log times (stamp + transport delay) shift the grid."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app

SAMPLE = Path(__file__).resolve().parents[2] / "sample_logs" / "pepper_script.mcap"


@pytest.mark.skipif(not SAMPLE.exists(), reason="sample_logs/pepper_script.mcap not generated")
def test_time_source_changes_the_clock(tmp_path):
    frames = {}
    for src in ("header", "log"):
        out = tmp_path / f"{src}.parquet"
        r = CliRunner().invoke(app, ["fuse", str(SAMPLE), "-o", str(out), "--time-source", src])
        assert r.exit_code == 0, r.output
        frames[src] = pl.read_parquet(out)
    h, lg = frames["header"], frames["log"]
    assert lg["t_ns"][0] >= h["t_ns"][0]
    # Same grid, other clock: the interpolated values differ (readings arrive after their stamps).
    common = h.join(lg, on="t_ns", suffix="_log")
    assert common.height > 100
    assert (common["j_HeadYaw"] - common["j_HeadYaw_log"]).abs().max() > 0
    bad = CliRunner().invoke(app, ["fuse", str(SAMPLE), "-o", str(tmp_path / "x.parquet"), "--time-source", "gps"])
    assert bad.exit_code == 2 and "gps" in bad.output
