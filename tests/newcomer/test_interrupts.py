"""Issue 25, item 1: Ctrl-C (SIGINT to the whole process group, as a terminal sends it) or
SIGTERM stops a dataset job at once: workers stopped, complete parts kept, the summary written
with ``cancelled`` rows, one line saying how many finished and that the same command resumes,
exit status 130; the same command then finishes the job with every recording once. Real jobs
over copies of a shipped sample, through the real console script."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import polars as pl
import pytest
from newcomer_cli import EXE, SAMPLE, cli, env

N = 20


@pytest.fixture
def many(tmp_path: Path) -> Path:
    d = tmp_path / "many"
    d.mkdir()
    for i in range(N):
        shutil.copy(SAMPLE, d / f"run{i:02d}.mcap")
    return d


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        kids += [int(k) for k in task.read_text().split()]
    return kids


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"


def interrupt(args: list[str], out: Path, tmp: Path, sig: signal.Signals, group: bool) -> tuple[subprocess.Popen, str, list[int]]:
    """Start the job, send ``sig`` once its first part lands (to the process group, as Ctrl-C in a
    terminal does, or to the driver alone, as ``kill`` does); its stderr and its workers' pids."""
    proc = subprocess.Popen(
        [EXE, *args], cwd=tmp, env=env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    end, workers = time.monotonic() + 300, []
    while time.monotonic() < end and proc.poll() is None and not list(out.glob("recording=*/part-0.parquet")):
        workers = _children(proc.pid) or workers
        time.sleep(0.02)
    assert proc.poll() is None, proc.communicate()
    workers = _children(proc.pid) or workers
    os.killpg(proc.pid, sig) if group else os.kill(proc.pid, sig)
    _, stderr = proc.communicate(timeout=120)
    return proc, stderr, workers


def check_interrupted(proc: subprocess.Popen, stderr: str, workers: list[int], out: Path) -> dict[str, str]:
    """The job ended as an interrupted one (see the module's docstring); the summary's statuses."""
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    [line] = [ln for ln in stderr.splitlines() if ln.startswith("interrupted:")]
    status = dict(pl.read_parquet(out / "summary.parquet").select("recording", "status").iter_rows())
    finished = sum(s != "cancelled" for s in status.values())
    assert line.startswith(f"interrupted: {finished} of {N} recordings finished") and "the same command again" in line
    assert len(status) == N and set(status.values()) <= {"ok", "cancelled"}
    assert "cancelled" in status.values(), "the job ran to its end: the interrupt did not stop it"
    parts = {p.parent.name.removeprefix("recording=") for p in out.glob("recording=*/part-0.parquet")}
    assert parts == {k for k, s in status.items() if s == "ok"}  # every complete part has its row, no other
    assert not [p for p in out.rglob("*") if p.name.endswith(".part")], "a temporary file was left"
    end = time.monotonic() + 10  # multiprocessing's resource tracker ends once it reads the driver's end
    while time.monotonic() < end and any(map(_alive, workers)):
        time.sleep(0.05)
    left = [Path(f"/proc/{w}/cmdline").read_bytes() for w in workers if _alive(w)]
    assert not left, f"a worker outlived the job: {left}"
    return status


@pytest.mark.slow
def test_ctrl_c_stops_a_local_job_and_the_same_command_resumes(many: Path, tmp_path: Path) -> None:
    out = tmp_path / "OUT"
    args = ["label", str(many), "-o", f"{out}/", "--workers", "2", "--no-physical"]
    proc, stderr, workers = interrupt(args, out, tmp_path, signal.SIGINT, group=True)
    assert len(workers) >= 2  # the job did run on worker processes
    status = check_interrupted(proc, stderr, workers, out)
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    after = dict(pl.read_parquet(out / "summary.parquet").select("recording", "status").iter_rows())
    assert {k for k, s in after.items() if s == "skipped"} == {k for k, s in status.items() if s == "ok"}
    assert set(after.values()) <= {"ok", "skipped"} and len(after) == N
    steps = pl.scan_parquet(f"{out}/recording=*/*.parquet", hive_partitioning=True).group_by("recording").len().collect()
    assert steps.height == N and steps["len"].n_unique() == 1  # every recording once, whole


@pytest.mark.slow
def test_sigterm_to_the_driver_stops_a_diff_control_job(many: Path, tmp_path: Path) -> None:
    out = tmp_path / "DEV"
    args = ["diff-control", str(many), "-o", f"{out}/", "--workers", "2"]
    status = check_interrupted(*interrupt(args, out, tmp_path, signal.SIGTERM, group=False), out)
    kept = pl.read_parquet(out / "deviations.parquet")["recording"].unique().to_list()
    assert set(kept) <= {k for k, s in status.items() if s == "ok"}  # the dataset's deviations: finished parts only
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 1, r.stderr  # every recording has its deviation: exit 1, none failed
    assert len(pl.read_parquet(out / "deviations.parquet")["recording"].unique()) == N


@pytest.mark.slow
def test_ctrl_c_in_one_worker_mode_and_a_single_file_command(many: Path, tmp_path: Path) -> None:
    """The driver running the recordings itself (``--workers 1``) stops the same way; a command
    on one file ends with one line and exit status 130 as well, its output not half-written."""
    out = tmp_path / "OUT"
    check_interrupted(*interrupt(["label", str(many), "-o", f"{out}/", "--workers", "1"], out, tmp_path, signal.SIGINT, True), out)
    proc = subprocess.Popen(
        [EXE, "simulate", "-o", "run.mcap", "--duration", "60"], cwd=tmp_path, env=env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    assert proc.stderr is not None
    first = proc.stderr.readline()  # said at once, before the seconds of simulating
    assert first.startswith("simulating pepper script, seed 0, into run.mcap"), first
    os.killpg(proc.pid, signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    assert proc.returncode == 130, rest
    assert [ln for ln in rest.splitlines() if ln.startswith("interrupted:")] and "Traceback" not in rest
    assert not (tmp_path / "run.mcap").exists()
