"""Inputs that are no recording file (a FIFO, a socket, a device, a link loop, bad metadata) are
refused in one sentence before anything is opened: a FIFO would block reading forever."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import RecordingError
from proprio_logs.ingest import inspect, messages

from ._gen import write_readings

runner = CliRunner()


@pytest.fixture(autouse=True)
def no_hang() -> Iterator[None]:
    """A regression would block on the FIFO forever: fail after 20 s instead."""
    def boom(*_: object) -> None:
        raise TimeoutError("reading blocked (a FIFO was opened)")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture()
def short_dir() -> Iterator[Path]:
    """A short path: a Unix socket's path must fit in 108 bytes."""
    d = Path(tempfile.mkdtemp(prefix="pl-", dir="/tmp"))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def _one_line_exit_2(args: list[str], expected: str) -> None:
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.output and "bug" not in r.output
    assert lines[0].endswith(expected), lines[0]
    if "--json" in args:  # the same error as the JSON document (issue 25, item 11)
        assert json.loads(r.stdout)["error"], r.stdout


def _refused(path: Path, expected: str, label: str | None = None) -> None:
    """``label``: what `label` says where it checks the path itself first (default ``expected``)."""
    with pytest.raises(RecordingError, match=f"^{re.escape(expected)}$"):
        inspect(path)
    _one_line_exit_2(["info", "--json", str(path)], expected)
    _one_line_exit_2(["label", str(path), "-o", str(path.parent / "out.csv")], label or expected)


SPECIAL = "not a file; proprio-logs reads regular files and rosbag2 folders. Save the recording to a file and pass that."


def test_fifo_is_refused_without_opening_it(short_dir: Path) -> None:
    fifo = short_dir / "live.mcap"
    os.mkfifo(fifo)
    _refused(fifo, f"Recording {fifo} is a named pipe (FIFO), {SPECIAL}")


def test_socket_and_device_are_refused(short_dir: Path) -> None:
    sock_path = short_dir / "s.bag"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.bind(str(sock_path))
        _refused(sock_path, f"Recording {sock_path} is a socket, {SPECIAL}")
    finally:
        sock.close()
    if Path("/dev/null").exists():
        with pytest.raises(RecordingError, match=r"^Recording /dev/null is a character device, not a file;"):
            inspect("/dev/null")


def test_symlink_loop_and_dangling_link(tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    a.symlink_to(b)
    b.symlink_to(a)
    _refused(a, f"Recording {a} is a symbolic link loop (following it never reaches a file); point the link at the recording.")
    dangling = tmp_path / "gone.bag"
    dangling.symlink_to(tmp_path / "nowhere.bag")
    _refused(dangling, f"Recording {dangling} is a symbolic link to {tmp_path / 'nowhere.bag'}, which does not exist; fix the link.")


def test_fifo_inside_a_rosbag2_folder_is_refused(short_dir: Path) -> None:
    bag = short_dir / "bag"
    bag.mkdir()
    os.mkfifo(bag / "bag_0.mcap")
    with pytest.raises(RecordingError, match=rf"^Storage file {bag / 'bag_0.mcap'} is a named pipe \(FIFO\), not a file; "
                                             r"proprio-logs reads regular files\. Save"):
        list(messages(bag))


def test_non_utf8_metadata_is_a_clear_error(tmp_path: Path, readings) -> None:
    bag = write_readings(tmp_path / "r2", readings, "rosbag2")
    meta = bag / "metadata.yaml"
    meta.write_bytes(meta.read_bytes().replace(b"sqlite3", b"sql\xffte3", 1))
    pos = meta.read_bytes().index(b"\xff")
    expected = (f"{meta} is not valid rosbag2 metadata (it is not UTF-8 text: byte 0xff at position {pos}). Fix it, "
                f"or move it out of the folder to read the folder's storage files without it.")
    _refused(bag, expected)


def test_yaml_that_is_no_metadata_names_the_fix(tmp_path: Path, readings) -> None:
    bag = write_readings(tmp_path / "r2", readings, "rosbag2")
    (bag / "metadata.yaml").write_text("just: [a, list\n")
    r = runner.invoke(app, ["info", "--json", str(bag)])
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "is not valid rosbag2 metadata (" in r.stderr and r.stderr.strip().endswith("without it.")
    assert json.loads(r.stdout)["error"].endswith("without it.")


def test_a_folder_without_metadata_then_reads(tmp_path: Path, readings) -> None:
    """The fix the metadata error names works: the storage file is read on its own."""
    bag = write_readings(tmp_path / "r2", readings, "rosbag2")
    (bag / "metadata.yaml").unlink()
    r = runner.invoke(app, ["info", "--json", str(bag)])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert info["warnings"][0] == f"{bag} has no metadata.yaml: read its .db3 file, as `ros2 bag reindex` would."
    assert {t["topic"]: t["count"] for t in info["topics"]}["/joint_states"] == len(readings.joint_t)


def test_a_folder_of_unrelated_mcaps_is_many_recordings_not_one(tmp_path: Path) -> None:
    """Without metadata.yaml, only files named as one split bag (<name>_<k>.mcap) are one recording."""
    from proprio_logs.errors import UnsupportedFormatError
    from proprio_logs.fleet import expand_inputs
    from proprio_logs.ingest import messages
    from proprio_logs.ingest.bag.rosbag2 import split_bag_files
    from proprio_logs.ingest.formats import open_source
    from proprio_logs.writers import RecordingWriter

    loose, split = tmp_path / "loose", tmp_path / "split"
    loose.mkdir()
    split.mkdir()
    for folder, names in ((loose, ["run_a.mcap", "run_b.mcap"]), (split, [f"bag_{k}.mcap" for k in (0, 1, 2, 10, 3, 4, 5, 6, 7, 8, 9)])):
        for i, name in enumerate(names):
            with RecordingWriter(folder / name) as w:
                w.write("/chatter", "std_msgs/msg/String", 1_000 + i, {"data": name})
    with pytest.raises(UnsupportedFormatError, match=r"loose holds 2 \.mcap files but no metadata\.yaml, and their names "
                                                     r"are not one split bag's .*: they are 2 recordings\."):
        inspect(loose)
    assert [p.name for p in split_bag_files(split)][-2:] == ["bag_9.mcap", "bag_10.mcap"]
    src = open_source(split)
    assert [f.path.name for f in src.files] == [f"bag_{k}.mcap" for k in range(11)]  # type: ignore[attr-defined]
    src.close()
    assert len(list(messages(split))) == 11
    assert expand_inputs([str(tmp_path)]) == [loose / "run_a.mcap", loose / "run_b.mcap", split]
