"""The machine refusing a write or a port is the user's error: one line naming the output or the
flag, exit 2, no "This is a bug", no half output, the old output kept."""

from __future__ import annotations

import errno
import socket
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from io_cli import SAMPLE, cli, error_lines, tree

from proprio_logs._io import environment_errno, os_error_text


def one_error(r: subprocess.CompletedProcess, *needles: str) -> str:
    """The run failed with exit 2 and one error line holding every needle."""
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = error_lines(r.stderr)
    assert len(lines) == 1, lines
    assert "bug" not in r.stderr and "Traceback" not in r.stderr and "\x1b[" not in r.stderr, r.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(
    ("args", "out"),
    [
        (("fuse", SAMPLE, "-o", "{d}/a.parquet"), "a.parquet"),
        (("fuse", SAMPLE, "-o", "{d}/old.parquet", "--force"), "old.parquet"),
        (("view", SAMPLE, "-o", "{d}/old.rrd", "--force"), "old.rrd"),
        (("label", SAMPLE, "-o", "{d}/old.mcap", "--force", "--no-physical"), "old.mcap"),
    ],
    ids=["fuse", "fuse-force", "view-force", "label-mcap-force"],
)
def test_a_full_disk_is_one_line_and_leaves_the_old_output(
    full_disk: Path, tmp_path: Path, args: tuple, out: str
) -> None:
    before = tree(full_disk)
    r = cli(*(str(a).format(d=full_disk) for a in args), cwd=tmp_path)
    one_error(r, "--output: Cannot write", f"{full_disk / out}: no space left on the device")
    assert tree(full_disk) == before  # the old output as it was, no temporary left behind


@pytest.mark.slow
def test_a_rosbag2_on_a_full_disk_is_one_line_and_leaves_nothing(full_disk: Path, tmp_path: Path) -> None:
    before = tree(full_disk)
    r = cli("simulate", "-o", full_disk / "run", "--format", "rosbag2", "--duration", "1.5", cwd=tmp_path)
    one_error(r, "--output: Cannot write", "no space left on the device")
    assert tree(full_disk) == before


def test_a_read_only_disk_is_one_line_before_any_work(read_only: Path, tmp_path: Path) -> None:
    before = tree(read_only)
    r = cli("fuse", SAMPLE, "-o", read_only / "old.parquet", "--force", cwd=tmp_path)
    one_error(r, f"--output: Cannot write {read_only / 'old.parquet'}: the file system is read-only")
    assert tree(read_only) == before
    r = cli("diff-control", SAMPLE, "--csv", read_only / "devs.csv", cwd=tmp_path)
    one_error(r, "--csv: Cannot write", "read-only")


def test_a_folder_this_user_cannot_write_is_one_line(tmp_path: Path, unprivileged: list[str]) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        r = cli("view", SAMPLE, "-o", locked / "a.rrd", cwd=tmp_path, prefix=unprivileged)
        one_error(r, f"--output: Cannot write {locked / 'a.rrd'}: permission denied")
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o755)


@pytest.fixture
def busy_port() -> Iterator[int]:
    """A port another program listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("flag", ["--web-port", "--grpc-port"])
def test_view_web_on_a_busy_port_is_one_line(tmp_path: Path, busy_port: int, flag: str) -> None:
    other = "--grpc-port" if flag == "--web-port" else "--web-port"
    r = cli("view", SAMPLE, "--web", flag, str(busy_port), other, str(_free_port()), cwd=tmp_path, timeout=120)
    one_error(r, f"error: {flag} {busy_port} is in use by another program")
    assert r.stderr.count("\n") == 1 and r.stdout == ""  # not a viewer log line, not a warning


def test_oserrors_of_the_machine_are_recognised_from_real_failures(full_disk: Path, read_only: Path) -> None:
    import polars as pl

    with pytest.raises(OSError) as ro:
        (read_only / "x").write_text("x")
    assert environment_errno(ro.value) == errno.EROFS
    assert os_error_text(ro.value) == f"Cannot use {read_only / 'x'}: the file system is read-only."
    with pytest.raises(Exception) as full:  # noqa: PT011 (polars says ENOSPC in its own ComputeError)
        pl.DataFrame({"a": range(100_000)}).write_parquet(full_disk / "x.parquet")
    assert not isinstance(full.value, OSError) and environment_errno(full.value) == errno.ENOSPC
    assert environment_errno(ValueError("no such thing")) is None


def test_cli_errors_says_an_oserror_of_the_machine_in_one_line(read_only: Path) -> None:
    """The last resort for an OSError no stage turned into an error of ours: one line, exit 2."""
    import typer
    from typer.testing import CliRunner

    from proprio_logs.cli._common import cli_errors

    app = typer.Typer()

    @app.command()
    @cli_errors
    def touch(path: Path) -> None:
        path.write_text("x")

    r = CliRunner().invoke(app, [str(read_only / "x")])
    assert r.exit_code == 2
    assert r.output.strip() == f"error: Cannot use {read_only / 'x'}: the file system is read-only."


def test_an_inputs_error_inside_a_write_stays_the_inputs(tmp_path: Path) -> None:
    """Reading another file while writing fails with that file's error, not "Cannot write OUT"."""
    from proprio_logs._io import atomic_path

    with pytest.raises(FileNotFoundError), atomic_path(tmp_path / "out.txt") as tmp:
        tmp.write_text((tmp_path / "missing-input.txt").read_text())
    assert list(tmp_path.iterdir()) == []
