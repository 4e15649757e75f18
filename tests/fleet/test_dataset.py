"""A fleet dataset that stays true (issue 26): ids stable as inputs are added, one job per
``OUT/`` at a time, parts only inside ``OUT/``, a user's files never replaced, the summary
agreeing with the parts after adds, deletes, failures and concurrent jobs, and environment
errors as one input's error. Through the real console script, read back with polars."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import polars as pl
import pytest

from proprio_logs._io import MARKER
from proprio_logs.errors import OutputError
from proprio_logs.fleet import Command, JobSpec, Status, expand_inputs, run_fleet
from proprio_logs.fleet.dataset import write_part

from .conftest import ROOT, SAMPLE

CLI = str(Path(sys.executable).with_name("proprio-logs"))


def cli(*args: object) -> subprocess.CompletedProcess:
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=300)


def readme_query(out: Path) -> pl.DataFrame:
    """The README's fleet question ("Many recordings"), run on ``out``."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Many recordings") :]
    start = section.index("```python") + len("```python")
    code = section[start : section.index("```", start)].replace('"OUT/', f'"{out}/')
    code = code.replace("print(", "result = (")
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 (the README's own snippet)
    return scope["result"]


def summary(out: Path) -> dict[str, dict]:
    rows = pl.read_parquet(out / "summary.parquet").to_dicts()
    assert len({r["recording"] for r in rows}) == len(rows)
    return {r["recording"]: r for r in rows}


def statuses(out: Path) -> dict[str, str]:
    return {k: v["status"] for k, v in summary(out).items()}


def agrees(out: Path) -> dict[str, str]:
    """The README's query over ``recording=*/*.parquet`` covers exactly the summary's rows with a
    part (``ok``, ``skipped``), each with as many steps as the summary says; returns the statuses."""
    s = summary(out)
    with_part = {k for k, v in s.items() if v["status"] in ("ok", "skipped")}
    hours = readme_query(out)
    assert set(hours["recording"]) == with_part, (hours, s)
    steps = (
        pl.scan_parquet(f"{out}/recording=*/*.parquet", hive_partitioning=True).group_by("recording").len().collect()
    )
    assert dict(steps.iter_rows()) == {k: s[k]["steps"] for k in with_part}
    return {k: v["status"] for k, v in s.items()}


def test_ids_stay_when_a_subfolder_appears_or_a_glob_spans_folders(tmp_path) -> None:
    fleet, out = tmp_path / "fleet", tmp_path / "OUT"
    (fleet / "robot1").mkdir(parents=True)
    shutil.copy(SAMPLE, fleet / "robot1" / "day1.mcap")
    r = cli("label", f"{fleet}/", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 0, r.stderr
    assert agrees(out) == {"robot1__day1.mcap": "ok"}  # relative to fleet/, not to robot1/
    (fleet / "robot2").mkdir()
    shutil.copy(SAMPLE, fleet / "robot2" / "day2.mcap")
    r = cli("label", f"{fleet}/", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 0 and "1 ok, 1 skipped (unchanged)" in r.stderr, r.stderr
    assert agrees(out) == {"robot1__day1.mcap": "skipped", "robot2__day2.mcap": "ok"}
    r = cli("label", f"{fleet}/**/*.mcap", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 0 and "0 ok, 2 skipped (unchanged)" in r.stderr, r.stderr
    assert agrees(out) == {"robot1__day1.mcap": "skipped", "robot2__day2.mcap": "skipped"}


@pytest.fixture()
def three(tmp_path) -> Path:
    """``fleet/robot1/{a,b}.mcap`` and ``fleet/robot2/c.mcap``: copies of the interference sample."""
    fleet = tmp_path / "fleet"
    for rel in ("robot1/a.mcap", "robot1/b.mcap", "robot2/c.mcap"):
        (fleet / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SAMPLE, fleet / rel)
    return fleet


IDS = ["robot1__a.mcap", "robot1__b.mcap", "robot2__c.mcap"]


def _error_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("error:")]


def test_a_second_job_on_one_out_fails_cleanly_while_the_first_completes(three, tmp_path) -> None:
    out = tmp_path / "OUT"
    first = subprocess.Popen(
        [CLI, "label", f"{three}/", "-o", f"{out}/", "--workers", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and first.poll() is None:  # the lock holds the driver's pid
            if (out / ".lock").is_file() and (out / ".lock").read_text().strip() == str(first.pid):
                break
            time.sleep(0.005)
        os.kill(first.pid, signal.SIGSTOP)  # held mid-job, so the second surely overlaps it
        assert first.poll() is None, "the first job ended before the second could start"
        for cmd in ("diff-control", "label"):
            second = cli(cmd, f"{three}/", "-o", f"{out}/", "--workers", 1)
            assert second.returncode == 2, second.stderr
            assert _error_lines(second.stderr) == [
                f"error: --output: {out}/ is in use by another proprio-logs job (pid {first.pid}); wait for it to end, or "
                "write into another folder."
            ]
    finally:
        os.kill(first.pid, signal.SIGCONT)
    _, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    assert agrees(out) == dict.fromkeys(IDS, "ok") and not (out / "deviations.parquet").exists()
    after = cli("diff-control", f"{three}/", "-o", f"{out}/")  # later, the other command still is not mixed in
    assert after.returncode == 2 and _error_lines(after.stderr) == [
        f"error: --output: Folder {out} holds a dataset of 'label'; write the 'diff-control' one into another folder."
    ]
    assert agrees(out) == dict.fromkeys(IDS, "ok")


def test_a_folder_of_someone_elses_files_is_never_written(three, tmp_path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    pl.DataFrame({"a": [1, 2]}).write_parquet(mine / "summary.parquet")
    (mine / "notes.txt").write_text("my notes\n")
    before = {p.name: p.read_bytes() for p in mine.iterdir()}
    for cmd, force in (("label", ()), ("label", ("--force",)), ("diff-control", ("--force",))):
        r = cli(cmd, three, "-o", mine, *force)
        assert r.returncode == 2 and _error_lines(r.stderr) == [
            f"error: --output: {mine}/ holds files proprio-logs did not write; choose an empty or new folder."
        ], r.stderr
        assert {p.name: p.read_bytes() for p in mine.iterdir()} == before  # not even a lock file
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli("label", three / "robot2", "-o", empty).returncode == 0
    assert agrees(empty) == {"c.mcap": "ok"} and (empty / MARKER).is_file()
    # A dataset written before the marker existed is still ours: resumed, not refused.
    (empty / MARKER).unlink()
    (empty / ".lock").unlink()
    r = cli("label", three / "robot2", "-o", empty)
    assert r.returncode == 0 and "0 ok, 1 skipped" in r.stderr, r.stderr
    assert json.loads((empty / MARKER).read_text())["command"] == "label"


def test_a_linked_partition_is_not_followed(three, tmp_path) -> None:
    out, elsewhere = tmp_path / "OUT", tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert cli("label", f"{three}/", "-o", f"{out}/", "--workers", 1).returncode == 0
    shutil.rmtree(out / "recording=robot1__a.mcap")
    (out / "recording=robot1__a.mcap").symlink_to(elsewhere, target_is_directory=True)
    r = cli("label", f"{three}/", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 2 and "0 ok, 2 skipped (unchanged), 1 failed" in r.stderr, r.stderr
    assert _error_lines(r.stderr) == [
        f"error: {three / 'robot1' / 'a.mcap'}: {out / 'recording=robot1__a.mcap'} is a symbolic link; parts are "
        f"written only inside {out}/, so remove the link and run again."
    ]
    assert list(elsewhere.iterdir()) == []  # nothing landed outside OUT/
    assert agrees(out) == {"robot1__a.mcap": "error", "robot1__b.mcap": "skipped", "robot2__c.mcap": "skipped"}
    r = cli("label", f"{three}/", "-o", f"{out}/", "--force", "--workers", 1)  # --force follows no link either
    assert r.returncode == 2 and list(elsewhere.iterdir()) == [] and (out / "recording=robot1__a.mcap").is_symlink()
    (out / "recording=robot1__a.mcap").unlink()
    r = cli("label", f"{three}/", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 0 and agrees(out) == {"robot1__a.mcap": "ok", **dict.fromkeys(IDS[1:], "skipped")}
    # Made after the driver looked (a race): the worker's own write refuses it too.
    (out / "recording=robot1__b.mcap" / "part-0.parquet").unlink()
    (out / "recording=robot1__b.mcap").rmdir()
    (out / "recording=robot1__b.mcap").symlink_to(elsewhere, target_is_directory=True)
    with pytest.raises(OutputError, match="is a symbolic link; parts are written only inside"):
        write_part(out, "robot1__b.mcap", pl.DataFrame({"t_ns": [1]}), {})
    assert list(elsewhere.iterdir()) == []


def _notes(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("note:")]


def test_summary_and_parts_agree_after_adds_deletes_failures_and_other_jobs(three, tmp_path) -> None:
    out = tmp_path / "OUT"
    assert cli("label", f"{three}/", "-o", f"{out}/", "--workers", 1).returncode == 0
    (three / "robot3").mkdir()
    shutil.copy(SAMPLE, three / "robot3" / "d.mcap")
    assert cli("label", three, "-o", out, "--workers", 1).returncode == 0
    assert agrees(out) == {**dict.fromkeys(IDS, "skipped"), "robot3__d.mcap": "ok"}

    (three / "robot1" / "b.mcap").unlink()  # deleted: its part goes, said so
    r = cli("label", three, "-o", out, "--workers", 1)
    assert r.returncode == 0 and _notes(r.stderr) == [
        f"note: removed {out}/recording=robot1__b.mcap (its input is gone: {three / 'robot1' / 'b.mcap'})"
    ]
    assert agrees(out) == dict.fromkeys(["robot1__a.mcap", "robot2__c.mcap", "robot3__d.mcap"], "skipped")

    (three / "robot2" / "c.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)  # now failing: part removed
    r = cli("label", three, "-o", out, "--workers", 1)
    assert (
        r.returncode == 2
        and len(_error_lines(r.stderr)) == 1
        and _notes(r.stderr)
        == [f"note: removed {out}/recording=robot2__c.mcap (its input now fails: {three / 'robot2' / 'c.mcap'})"]
    )
    assert agrees(out) == {"robot1__a.mcap": "skipped", "robot2__c.mcap": "error", "robot3__d.mcap": "skipped"}

    # Another job over other inputs adds to the dataset; the same file under another root (a
    # narrower folder named) replaces its part, so it never counts twice.
    r = cli("label", three / "robot3", "-o", out, "--workers", 1)
    assert (
        r.returncode == 0
        and "with 2 kept from earlier jobs" in r.stderr
        and _notes(r.stderr)
        == [
            f"note: removed {out}/recording=robot3__d.mcap (its input is now recording=d.mcap: {three / 'robot3' / 'd.mcap'})"
        ]
    )
    assert agrees(out) == {"robot1__a.mcap": "skipped", "robot2__c.mcap": "error", "d.mcap": "ok"}
    other = tmp_path / "other"
    other.mkdir()
    shutil.copy(SAMPLE, other / "d.mcap")
    r = cli("label", other, "-o", out)  # would replace robot3/d.mcap's recording: refused before any work
    assert r.returncode == 2 and _error_lines(r.stderr) == [
        f"error: Input {other / 'd.mcap'} would be recording=d.mcap, which {out}/ holds for {three / 'robot3' / 'd.mcap'}; "
        "give their common folder instead, or write into another folder."
    ]
    (other / "d.mcap").rename(other / "e.mcap")
    (out / "summary.parquet").unlink()  # as a job killed before its summary leaves it: rows from the parts
    r = cli("label", other, "-o", out)
    assert r.returncode == 0, r.stderr
    assert agrees(out) == {"robot1__a.mcap": "ok", "d.mcap": "ok", "e.mcap": "ok"}


def test_diff_control_jobs_add_up_in_deviations_parquet(three, tmp_path) -> None:
    out = tmp_path / "DEV"
    r = cli("diff-control", three / "robot1", "-o", f"{out}/", "--workers", 1)
    assert r.returncode == 1, r.stderr  # the interference sample: one deviation each
    r = cli("diff-control", three / "robot2", "-o", out, "--workers", 1, "--json")
    assert (
        r.returncode == 1
        and f"1 deviation in {out / 'deviations.parquet'} (3 with the kept recordings')" in r.stderr
    )
    assert [d["recording"] for d in json.loads(r.stdout)] == ["c.mcap"]  # --json: this job's
    devs = pl.read_parquet(out / "deviations.parquet")
    parts = pl.scan_parquet(f"{out}/recording=*/*.parquet", hive_partitioning=True).collect()
    assert devs.sort("recording").equals(parts.select(devs.columns).sort("recording"))
    assert devs["recording"].to_list() == ["a.mcap", "b.mcap", "c.mcap"]
    assert {k: v["deviations"] for k, v in summary(out).items()} == {"a.mcap": 1, "b.mcap": 1, "c.mcap": 1}


def _as_unprivileged(base: Path) -> list[str]:
    """The command prefix that runs the CLI as a user who cannot read a mode-000 folder: as
    ourselves when not root, else as ``nobody`` through setpriv (``base`` given to them)."""
    if os.geteuid() != 0:
        return []
    import pwd

    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: no user here to whom a folder can be unreadable")
    nobody = pwd.getpwnam("nobody")
    prefix = [setpriv, f"--reuid={nobody.pw_uid}", f"--regid={nobody.pw_gid}", "--clear-groups"]
    probe = subprocess.run([*prefix, CLI, "--version"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"the CLI does not start as nobody here: {probe.stderr.strip()[:200]}")
    for path in [base, *base.rglob("*")]:
        os.chown(path, nobody.pw_uid, nobody.pw_gid)
    return prefix


@pytest.fixture()
def shared_tmp():
    """A folder outside pytest's own (which is private to its user), removed afterwards."""
    base = Path(tempfile.mkdtemp(prefix="proprio-fleet-"))
    base.chmod(0o755)
    yield base
    for p in [base, *base.rglob("*")]:
        if not p.is_symlink():
            p.chmod(0o755 if p.is_dir() else 0o644)
    shutil.rmtree(base)


def test_an_unreadable_folder_or_file_is_one_inputs_error_and_the_job_goes_on(shared_tmp) -> None:
    fleet, out = shared_tmp / "fleet", shared_tmp / "OUT"
    for rel in ("robot1/a.mcap", "robot2/b.mcap", "robot3/c.mcap"):
        (fleet / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(SAMPLE, fleet / rel)
    prefix = _as_unprivileged(shared_tmp)
    (fleet / "robot2").chmod(0o000)
    (fleet / "robot3" / "c.mcap").chmod(0o000)

    def job() -> subprocess.CompletedProcess:
        return subprocess.run(
            [*prefix, CLI, "label", f"{fleet}/", "-o", f"{out}/", "--workers", "1"],
            capture_output=True,
            text=True,
            timeout=300,
            env={**os.environ, "HOME": str(shared_tmp)},
        )

    r = job()
    assert r.returncode == 2 and "unexpected" not in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert "3 recordings: 1 ok, 0 skipped (unchanged), 2 failed" in r.stderr
    assert _error_lines(r.stderr) == [
        f"error: Cannot read folder {fleet / 'robot2'} (Permission denied); its recordings were "
        "not searched. Fix its permissions and run again.",
        f"error: Recording {fleet / 'robot3' / 'c.mcap'} cannot be read (Permission "
        "denied); check its permissions.",
    ]
    assert agrees(out) == {"robot1__a.mcap": "ok", "robot2": "error", "robot3__c.mcap": "error"}
    assert summary(out)["robot2"]["path"] == str(fleet / "robot2")
    (fleet / "robot2").chmod(0o755)  # fixed: its recordings join, its folder's error row goes
    (fleet / "robot3" / "c.mcap").chmod(0o644)
    r = job()
    assert r.returncode == 0 and _notes(r.stderr) == [
        f"note: dropped robot2 from the summary (its folder was searched this time: {fleet / 'robot2'})"
    ], r.stderr
    assert agrees(out) == {"robot1__a.mcap": "skipped", "robot2__b.mcap": "ok", "robot3__c.mcap": "ok"}


def test_a_row_with_a_relative_path_is_kept_not_judged_gone(three, tmp_path, monkeypatch) -> None:
    """Summaries written before paths were absolute name inputs relative to a folder we cannot
    know: from elsewhere such an input looks gone, so its part is kept rather than removed."""
    out = tmp_path / "OUT"
    monkeypatch.chdir(tmp_path)
    report = run_fleet(JobSpec(Command.LABEL, out=out), expand_inputs(["fleet/robot1/a.mcap"]), workers=1)
    assert [r.status for r in report.results] == [Status.OK]
    rows = pl.read_parquet(out / "summary.parquet").with_columns(pl.lit("fleet/robot1/a.mcap").alias("path"))
    rows.write_parquet(out / "summary.parquet")
    monkeypatch.chdir(three)  # where "fleet/robot1/a.mcap" does not exist
    report = run_fleet(JobSpec(Command.LABEL, out=out), expand_inputs([three / "robot2"]), workers=1)
    assert report.kept == 1 and report.removed == [] and agrees(out) == {"a.mcap": "ok", "c.mcap": "ok"}
