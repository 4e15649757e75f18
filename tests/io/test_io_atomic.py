"""Outputs are written atomically, with ordinary permissions, and never over an input."""

from __future__ import annotations

import os
import stat

import pytest

from proprio_logs._io import atomic_path, check_output
from proprio_logs.errors import OutputError


def test_atomic_path_renames_on_success_with_plain_mode(tmp_path):
    out = tmp_path / "a.txt"
    with atomic_path(out) as tmp:
        assert tmp.parent == tmp_path and tmp != out
        tmp.write_text("x")
        assert not out.exists()
    assert out.read_text() == "x"
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~mask
    assert list(tmp_path.iterdir()) == [out]


def test_atomic_path_leaves_target_untouched_on_error(tmp_path):
    out = tmp_path / "a.txt"
    out.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("new")
        raise RuntimeError("boom")
    assert out.read_text() == "old"
    assert list(tmp_path.iterdir()) == [out]


def test_check_output_refuses_inputs_and_existing(tmp_path):
    rec = tmp_path / "rec.mcap"
    rec.write_bytes(b"x")
    with pytest.raises(OutputError, match="is an input file; inputs are never overwritten"):
        check_output(rec, inputs=[rec], force=True)
    with pytest.raises(OutputError, match="exists; pass --force to replace it"):
        check_output(rec)
    assert check_output(rec, force=True) == rec
    with pytest.raises(OutputError, match="does not exist"):
        check_output(tmp_path / "no" / "x.parquet")


def test_two_label_runs_on_one_output_leave_one_complete_output(tmp_path):
    """Two `label` processes writing the same file at once: one whole output, no mixed or partial one."""
    import subprocess
    import sys
    from pathlib import Path

    import polars as pl

    sample = Path(__file__).parents[2] / "sample_logs" / "pepper_interference.mcap"
    out = tmp_path / "same.labels.parquet"
    exe = str(Path(sys.executable).parent / "proprio-logs")
    cmd = [exe, "label", str(sample), "-o", str(out), "--force", "--no-physical"]
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    runs = [subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env) for _ in range(2)]
    assert [p.wait(timeout=300) for p in runs] == [0, 0], [p.stderr.read() for p in runs]
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]  # no .part left behind
    ref = tmp_path / "ref.labels.parquet"
    assert subprocess.run([*cmd[:3], "-o", str(ref), "--no-physical"], env=env, capture_output=True).returncode == 0
    assert pl.read_parquet(out).equals(pl.read_parquet(ref))
