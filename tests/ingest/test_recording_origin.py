"""One time origin: a recording's start is its first message, as `info` reports it, and every
"seconds from the start" (diff-control's ``start_s``) counts from it, not from the first sensor reading."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.ingest import open_recording
from proprio_logs.ingest.recording import inspect

SAMPLE = Path(__file__).resolve().parents[2] / "sample_logs" / "pepper_interference.mcap"


def test_start_is_the_first_message_for_info_and_deviations() -> None:
    info_start = inspect(SAMPLE).start_ns
    rec = open_recording(SAMPLE)
    first_reading = min(int(s.t_ns[0]) for s in rec.streams.values())
    assert rec.meta.start_ns == info_start < first_reading  # the annotation comes before any reading
    r = CliRunner().invoke(app, ["diff-control", str(SAMPLE), "--json"])
    assert r.exit_code in (0, 1), r.output
    devs = json.loads(r.stdout)
    assert devs and all(d["start_s"] == (d["start_ns"] - info_start) / 1e9 for d in devs)
