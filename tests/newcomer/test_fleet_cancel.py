"""Issue 25, item 1, in the library: `run_fleet` stopped by Ctrl-C while its workers run returns
a report with ``cancelled`` results, writes the summary with them, keeps every complete part and
leaves no worker and no temporary file; the same job again runs only what was cancelled."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import polars as pl
import pytest
from newcomer_cli import SAMPLE, env

from proprio_logs.fleet import Command, JobSpec, Status, expand_inputs, run_fleet

JOB = """
import json, sys
from pathlib import Path
from proprio_logs.fleet import Command, JobSpec, expand_inputs, run_fleet

report = run_fleet(JobSpec(Command.LABEL, out=Path(sys.argv[2]), physical=False), expand_inputs([sys.argv[1]]), workers=2)
print(json.dumps({"cancelled": len(report.cancelled), "statuses": [r.status.value for r in report.results]}))
"""


@pytest.mark.slow
def test_an_interrupted_run_fleet_reports_and_keeps_what_finished(tmp_path: Path) -> None:
    src, out = tmp_path / "many", tmp_path / "OUT"
    src.mkdir()
    for i in range(12):
        shutil.copy(SAMPLE, src / f"r{i:02d}.mcap")
    proc = subprocess.Popen(
        [sys.executable, "-c", JOB, str(src), str(out)], env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, start_new_session=True,
    )
    end = time.monotonic() + 300
    while time.monotonic() < end and proc.poll() is None and not list(out.glob("recording=*/part-0.parquet")):
        time.sleep(0.02)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the driver and its workers
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0 and "Traceback" not in stderr, stderr  # the library returned its report
    report = json.loads(stdout)
    assert report["cancelled"] >= 1 and set(report["statuses"]) <= {"ok", "cancelled"}
    rows = dict(pl.read_parquet(out / "summary.parquet").select("recording", "status").iter_rows())
    assert sorted(rows.values()) == sorted(report["statuses"])
    parts = {p.parent.name.removeprefix("recording=") for p in out.glob("recording=*/part-0.parquet")}
    assert parts == {k for k, s in rows.items() if s == "ok"}
    assert not [p for p in out.rglob("*.part")]
    again = run_fleet(JobSpec(Command.LABEL, out=out, physical=False), expand_inputs([src]), workers=1)
    assert again.count(Status.SKIPPED) == len(parts) and again.count(Status.OK) == 12 - len(parts)
    assert not again.cancelled
