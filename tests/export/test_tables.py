"""The one deviation serialiser (`export.tables`): JSON and CSV of the same records, the
dataset's table read back into them, and the documented extra columns."""

from __future__ import annotations

import json
import math

import polars as pl

from proprio_logs.export.tables import (
    DEVIATION_COLUMNS,
    deviation_records,
    deviations_frame,
    frame_deviation_records,
    write_deviation_records,
)
from proprio_logs.types import Deviation

DEVS = [
    Deviation(2_000_000_000, 3_500_000_000, "forward", "backward", 0.9, "interference", ("stand", "backward")),
    Deviation(5_000_000_000, 6_000_000_000, "forward", "stand", math.nan, "ignored-command", ("stand",)),
]


def test_json_and_csv_have_the_same_columns_and_values(tmp_path) -> None:
    records = deviation_records(DEVS, recording="run.mcap", t0_ns=1_000_000_000)
    write_deviation_records(records, json_path=tmp_path / "d.json", csv_path=tmp_path / "d.csv")
    doc = json.loads((tmp_path / "d.json").read_text())
    csv = pl.read_csv(tmp_path / "d.csv")
    assert [list(d) for d in doc] == [list(DEVIATION_COLUMNS)] * 2 and csv.columns == list(DEVIATION_COLUMNS)
    assert doc[0]["start_s"] == 1.0 and doc[0]["observed_sequence"] == ["stand", "backward"] and doc[1]["confidence"] is None
    assert csv["observed_sequence"].to_list() == ["stand>backward", "stand"] and csv["confidence"].null_count() == 1


def test_a_table_reads_back_into_the_records_and_extra_columns_follow(tmp_path) -> None:
    records = deviation_records(DEVS, recording="robot1__run.mcap", t0_ns=0)
    table = deviations_frame(DEVS, recording="robot1__run.mcap").with_columns(pl.lit("/data/robot1/run.mcap").alias("path"))
    back = frame_deviation_records(table)
    assert back == [{**r, "path": "/data/robot1/run.mcap"} for r in records]
    write_deviation_records(back, json_path=tmp_path / "d.json", csv_path=tmp_path / "d.csv", extra=("path",))
    assert json.loads((tmp_path / "d.json").read_text()) == back
    assert pl.read_csv(tmp_path / "d.csv").columns == [*DEVIATION_COLUMNS, "path"]
    write_deviation_records(back, csv_path=tmp_path / "plain.csv")  # without extra: exactly the columns
    assert pl.read_csv(tmp_path / "plain.csv").columns == list(DEVIATION_COLUMNS)
