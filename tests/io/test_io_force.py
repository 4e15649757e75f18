"""``--force`` replaces only what proprio-logs wrote: a file, or a folder carrying our marker and
nothing else; a user's folder, or notes added to a bag of ours, are never deleted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from io_cli import SAMPLE, cli, error_lines, tree

from proprio_logs._io import (
    MARKER,
    atomic_path,
    check_ours,
    check_output,
    foreign_entries,
    is_ours,
    mark_ours,
    replace_dir_atomically,
)
from proprio_logs.errors import OutputError
from proprio_logs.writers import RecordingWriter, to_builtin

T0 = 1_700_000_000_000_000_000


def users_folder(where: Path) -> Path:
    """A thesis folder: notes, a chapter folder with a draft."""
    (where / "chapter1").mkdir(parents=True)
    (where / "notes.txt").write_text("do not lose")
    (where / "chapter1" / "draft.tex").write_text("\\section{Intro}")
    return where


def write_bag(path: Path, fmt: str = "rosbag2", n: int = 3, value: float = 0.0) -> Path:
    with RecordingWriter(path, format=fmt) as w:
        for i in range(n):
            w.write("/joint_states", "sensor_msgs/msg/JointState", T0 + i * 10_000_000,
                    {"name": ["a"], "position": [value + i]})
    return path


def read_positions(path: Path) -> list[float]:
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as r:
        return [float(r.deserialize(raw, c.msgtype).position[0]) for c, _, raw in r.messages()]


@pytest.mark.parametrize("fmt", ["mcap-ros2", "bag", "rosbag2"])
def test_simulate_force_never_deletes_a_users_folder(tmp_path: Path, fmt: str) -> None:
    thesis = users_folder(tmp_path / "thesis")
    before = tree(thesis)
    r = cli("simulate", "-o", "thesis", "--force", "--format", fmt, "--duration", "1.5", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    [line] = error_lines(r.stderr)
    assert line.startswith("error: --output: Output thesis is a folder"), line
    assert "bug" not in r.stderr
    assert tree(thesis) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


@pytest.mark.slow
def test_simulate_force_replaces_its_own_bag_and_no_more(tmp_path: Path) -> None:
    args = ("simulate", "-o", "run", "--format", "rosbag2", "--duration", "1.5")
    assert cli(*args, cwd=tmp_path).returncode == 0
    run = tmp_path / "run"
    assert is_ours(run, "rosbag2") and foreign_entries(run) == []
    first = tree(run)
    r = cli(*args, "--seed", "1", "--force", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert tree(run) != first  # another seed, another recording, in place of ours
    from rosbags.highlevel import AnyReader

    with AnyReader([run]) as reader:  # rosbags reads a bag with our marker in it
        assert sum(1 for _ in reader.messages()) == sum(c.msgcount for c in reader.connections) > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left

    (run / "calibration.yaml").write_text("gain: 1.02")
    kept = tree(run)
    r = cli(*args, "--force", cwd=tmp_path)
    assert r.returncode == 2
    [line] = error_lines(r.stderr)
    assert "holds files proprio-logs did not write (calibration.yaml)" in line
    assert tree(run) == kept


@pytest.fixture(scope="module")
def bag2_input(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The interference sample as a rosbag2 bag, rewritten by the project's writer."""
    from rosbags.highlevel import AnyReader

    dst = tmp_path_factory.mktemp("input") / "interference"
    with AnyReader([SAMPLE]) as reader, RecordingWriter(dst, format="rosbag2") as w:
        for conn, t, raw in reader.messages():
            w.write(conn.topic, conn.msgtype, t, to_builtin(reader.deserialize(raw, conn.msgtype)))
    return dst


def users_bag(path: Path) -> Path:
    """A rosbag2 bag someone else wrote (rosbags' own writer, no marker), with their notes."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    String = ts.types["std_msgs/msg/String"]
    with Writer(path, version=9) as w:
        conn = w.add_connection("/note", "std_msgs/msg/String", typestore=ts)
        w.write(conn, T0, ts.serialize_cdr(String(data="x"), "std_msgs/msg/String"))
    (path / "notes.txt").write_text("field notes")
    (path / "calibration.yaml").write_text("gain: 1.02")
    return path


@pytest.mark.slow
def test_label_rosbag2_force_refuses_a_users_bag_and_replaces_ours(tmp_path: Path, bag2_input: Path) -> None:
    theirs = users_bag(tmp_path / "theirs")
    before = tree(theirs)
    r = cli("label", bag2_input, "-o", "theirs", "--force", "--no-physical", cwd=tmp_path)
    assert r.returncode == 2
    [line] = error_lines(r.stderr)
    assert "--output: Output theirs is a folder proprio-logs did not write" in line, r.stderr
    assert tree(theirs) == before

    for force in ((), ("--force",)):
        r = cli("label", bag2_input, "-o", "ours", "--no-physical", *force, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    from rosbags.highlevel import AnyReader

    with AnyReader([tmp_path / "ours"]) as reader:
        topics = {c.topic for c in reader.connections}
        assert "/activity/predicted" in topics and sum(1 for _ in reader.messages()) > 100
    assert is_ours(tmp_path / "ours", "rosbag2")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ours", "theirs"]


def test_an_interrupted_bag_write_leaves_the_old_output(tmp_path: Path) -> None:
    out = write_bag(tmp_path / "run", value=1.0)
    before = tree(out)
    with pytest.raises(RuntimeError), RecordingWriter(out, format="rosbag2") as w:
        w.write("/joint_states", "sensor_msgs/msg/JointState", T0, {"name": ["a"], "position": [9.0]})
        raise RuntimeError("the robot lost power")
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["run"]

    # A writer killed outright (SIGKILL) halfway: the old bag is whole; only its staging folder is left.
    script = (
        "import sys; from proprio_logs.writers import RecordingWriter\n"
        f"w = RecordingWriter({str(out)!r}, format='rosbag2')\n"
        f"w.write('/joint_states', 'sensor_msgs/msg/JointState', {T0}, {{'name': ['a'], 'position': [9.0]}})\n"
        "print('writing', flush=True); sys.stdin.read()\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout is not None and p.stdout.readline() == "writing\n"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert tree(out) == before
    assert read_positions(out) == [1.0, 2.0, 3.0]
    left = [p.name for p in tmp_path.iterdir() if p.name != "run"]
    assert len(left) == 1 and left[0].startswith(".run.") and left[0].endswith(".part")


def test_replace_dir_puts_the_old_folder_back_when_the_swap_fails(tmp_path: Path) -> None:
    out = write_bag(tmp_path / "run")
    before = tree(out)
    with pytest.raises(OutputError, match="Cannot write"):
        replace_dir_atomically(tmp_path / ".never-built", out)  # the second rename fails: no such folder
    assert tree(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_replace_dir_swaps_in_a_new_folder_of_ours(tmp_path: Path) -> None:
    out = write_bag(tmp_path / "run", value=1.0)
    (tmp_path / "stage").mkdir()
    built = write_bag(tmp_path / "stage" / "run", value=5.0)
    (built / MARKER).unlink()  # unmarked: replace_dir_atomically marks it as the kind given
    assert replace_dir_atomically(built, out, kind="rosbag2") == out
    assert read_positions(out) == [5.0, 6.0, 7.0] and is_ours(out, "rosbag2")
    with pytest.raises(OutputError, match="exists; pass --force"):
        replace_dir_atomically(tmp_path / "stage", out, force=False)


def test_a_file_output_never_replaces_a_folder(tmp_path: Path) -> None:
    ours = write_bag(tmp_path / "run")
    with pytest.raises(OutputError, match="is a folder; --force replaces a file, never a folder"):
        check_output(ours, force=True, folder=False)
    with pytest.raises(OutputError, match="is a folder"), atomic_path(ours) as tmp:
        tmp.write_text("x")
    assert is_ours(ours)
    plain = tmp_path / "plain.txt"
    plain.write_text("old")
    with pytest.raises(OutputError, match="is a file, and this output is a folder"):
        check_output(plain, force=True, folder=True)
    assert check_output(plain, force=True, folder=False) == plain  # a file is what --force replaces


def test_pipes_and_folders_holding_an_input_are_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="is no regular file"):
        check_output(fifo, force=True)
    ours = write_bag(tmp_path / "run")
    with pytest.raises(OutputError, match="is a folder holding the input"):
        check_output(ours, inputs=[ours / "run.db3"], force=True)


def test_a_marker_says_ours_only_when_it_is_our_json_in_a_real_folder(tmp_path: Path) -> None:
    d = tmp_path / "d"
    d.mkdir()
    (d / "a").write_text("1")
    assert not is_ours(d)
    mark_ours(d, "rosbag2")
    doc = json.loads((d / MARKER).read_text())
    assert doc["tool"] == "proprio-logs" and doc["kind"] == "rosbag2" and doc["files"] == ["a"]
    assert is_ours(d) and is_ours(d, "rosbag2") and not is_ours(d, "dataset")
    check_ours(d)
    (d / "b").write_text("added")
    assert foreign_entries(d) == ["b"]
    with pytest.raises(OutputError, match=r"holds files proprio-logs did not write \(b\)"):
        check_ours(d)

    grows = tmp_path / "dataset"
    grows.mkdir()
    mark_ours(grows, "dataset", fixed=False)
    (grows / "part").write_text("x")
    assert foreign_entries(grows) == []  # a growing folder lists nothing: all in it is ours

    link = tmp_path / "link"
    link.symlink_to(d)
    assert not is_ours(link)
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / MARKER).write_text('{"tool": "someone-else"}')
    assert not is_ours(fake)
    (fake / MARKER).unlink()
    (fake / MARKER).symlink_to(d / MARKER)
    assert not is_ours(fake)
