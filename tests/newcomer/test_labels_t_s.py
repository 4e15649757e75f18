"""Issue 25, item 14: the labels table has ``t_s``, seconds from the recording's start, the
seconds the console tables show, beside the absolute ``t_ns``; in a dataset's parts too."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest
from newcomer_cli import SAMPLE, cli

from proprio_logs.ingest import open_recording


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_labels_have_seconds_from_the_recording_start(tmp_path: Path, suffix: str) -> None:
    r = cli("label", SAMPLE, "-o", f"l{suffix}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    df = pl.read_parquet(tmp_path / "l.parquet") if suffix == ".parquet" else pl.read_csv(tmp_path / "l.csv")
    assert df.columns[:2] == ["t_ns", "t_s"]
    start = open_recording(SAMPLE).meta.start_ns
    assert df["t_s"].to_list() == pytest.approx(((df["t_ns"] - start) / 1e9).to_list())
    body = next(ln for ln in r.stdout.splitlines() if ln.startswith("body check:"))  # the console's seconds are t_s
    t = float(body.split()[2].split("-")[0])
    assert df.filter(pl.col("t_s").round(2) == t).height == 1


def test_dataset_parts_have_seconds_from_the_recording_start(tmp_path: Path) -> None:
    r = cli("label", SAMPLE, "-o", "OUT/", "--workers", "1", "--no-physical", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    df = pl.read_parquet(next((tmp_path / "OUT").glob("recording=*/part-0.parquet")))
    start = open_recording(SAMPLE).meta.start_ns
    assert df.columns[:3] == ["recording", "t_ns", "t_s"]
    assert df["t_s"].to_list() == pytest.approx(((df["t_ns"] - start) / 1e9).to_list())
