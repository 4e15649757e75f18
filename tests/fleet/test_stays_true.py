"""A fleet dataset that stays true (issue 26): ids stable as inputs are added, one job per
``OUT/`` at a time, parts only inside ``OUT/``, a user's files never replaced, the summary
agreeing with the parts after adds, deletes, failures and concurrent jobs, and environment
errors as one input's error. Through the real console script, read back with polars."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl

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
    steps = pl.scan_parquet(f"{out}/recording=*/*.parquet", hive_partitioning=True).group_by("recording").len().collect()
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
