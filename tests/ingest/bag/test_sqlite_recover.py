"""A rosbag2 sqlite3 bag cut short, or missing its metadata.yaml, reads what is readable, with a warning.

Bags are written by rosbags' rosbag2 writer (through RecordingWriter) and their ``.db3`` cut at
sampled points; the expected messages are the intact file's.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import RecordingError
from proprio_logs.ingest import inspect, messages
from proprio_logs.writers import RecordingWriter

from .._gen import T0, Readings, write_readings

runner = CliRunner()
WARNING = re.compile(
    r"^(?P<path>.+) is truncated \(it holds (?P<size>\d+) of the (?P<whole>\d+) bytes its SQLite header declares\): "
    r"recovered (?P<n>\d+) complete messages, every row SQLite can still read; the rest is lost\.$"
)


@pytest.fixture(scope="module")
def r2(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> Path:
    return write_readings(tmp_path_factory.mktemp("r2") / "bag", readings, "rosbag2")


def _cut_folder(r2: Path, dst: Path, n: int) -> Path:
    dst.mkdir()
    shutil.copy(r2 / "metadata.yaml", dst / "metadata.yaml")
    (dst / "bag.db3").write_bytes((r2 / "bag.db3").read_bytes()[:n])
    return dst


def _is_subsequence(part: list, whole: list) -> bool:
    it = iter(whole)
    return all(any(x == y for y in it) for x in part)


def test_cut_db3_keeps_readable_rows_in_order(tmp_path: Path, r2: Path) -> None:
    full = list(messages(r2))
    size = (r2 / "bag.db3").stat().st_size
    cuts = sorted({*(size * i // 16 for i in range(1, 16)), size - 1, size - 4096, 100, 4096})
    counts = []
    for cut in cuts:
        folder = _cut_folder(r2, tmp_path / f"cut{cut}", cut)
        for target in (folder, folder / "bag.db3"):  # the folder and the lone storage file
            try:
                got = list(messages(target))
            except RecordingError as err:
                assert re.match(rf"^{re.escape(str(folder / 'bag.db3'))} is truncated \(it holds {cut} of the {size} bytes "
                                r"its SQLite header declares\) and (has no readable messages and topics tables|not one of "
                                r"its messages can be read); nothing can be recovered from it\.$", str(err)), str(err)
                got = []
            else:
                (w,) = inspect(target).warnings
                m = WARNING.match(w)
                assert m and m["path"] == str(folder / "bag.db3") and int(m["n"]) == len(got) > 0
                assert int(m["size"]) == cut and int(m["whole"]) == size
            assert _is_subsequence(got, full)
        counts.append(len(got))
    assert counts == sorted(counts)  # more bytes never give fewer messages
    assert counts[-1] >= 0.95 * len(full) and counts[0] == 0


def test_nothing_readable_is_exit_2_with_one_line(tmp_path: Path, r2: Path) -> None:
    folder = _cut_folder(r2, tmp_path / "head", 3000)
    for args in (["info", "--json", str(folder)], ["label", str(folder), "-o", str(tmp_path / "x.csv")]):
        r = runner.invoke(app, args)
        assert r.exit_code == 2, r.output
        (line,) = r.stderr.strip().splitlines()  # with --json, stdout holds the same error as a document
        assert line.endswith("is truncated (it holds 3000 of the "
                             f"{(r2 / 'bag.db3').stat().st_size} bytes its SQLite header declares) and has no readable "
                             "messages and topics tables; nothing can be recovered from it.")


def test_cli_info_and_label_on_a_cut_db3(tmp_path: Path, r2: Path) -> None:
    folder = _cut_folder(r2, tmp_path / "cut", (r2 / "bag.db3").stat().st_size * 3 // 4)
    before = hashlib.sha256((folder / "bag.db3").read_bytes()).hexdigest()
    n = len(list(messages(folder)))
    r = runner.invoke(app, ["info", "--json", str(folder)])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert sum(t["count"] for t in info["topics"]) == n and WARNING.match(info["warnings"][0])
    r = runner.invoke(app, ["label", str(folder), "-o", str(tmp_path / "cut.csv")])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "cut.csv").is_file() and f"recovered {n} complete messages" in r.output
    assert hashlib.sha256((folder / "bag.db3").read_bytes()).hexdigest() == before
    assert sorted(p.name for p in folder.iterdir()) == ["bag.db3", "metadata.yaml"]


def _chatter(path: Path, start: int, n: int) -> Path:
    with RecordingWriter(path, format="rosbag2") as w:
        for i in range(start, start + n):
            w.write("/chatter", "std_msgs/msg/String", T0 + i * 10_000_000, {"data": f"hello {i}"})
    return path


def test_several_db3_without_metadata_read_as_one_recording(tmp_path: Path) -> None:
    """What ``ros2 bag record`` leaves when killed before it writes metadata.yaml, split in two."""
    parts = [_chatter(tmp_path / f"part{k}", k * 50, 50) for k in range(2)]
    bag = tmp_path / "split"
    bag.mkdir()
    for k, part in enumerate(parts):
        shutil.copy(part / f"part{k}.db3", bag / f"split_{k}.db3")
    got = list(messages(bag))
    assert [m.log_time_ns for m in got] == [T0 + i * 10_000_000 for i in range(100)]
    assert got == list(messages(parts[0])) + list(messages(parts[1]))
    meta = inspect(bag)
    assert meta.topics["/chatter"].count == 100
    assert meta.warnings == [f"{bag} has no metadata.yaml: read its 2 .db3 files as one recording, as `ros2 bag reindex` would."]


def test_missing_metadata_and_a_cut_storage_file(tmp_path: Path, r2: Path) -> None:
    folder = _cut_folder(r2, tmp_path / "crash", (r2 / "bag.db3").stat().st_size // 2)
    (folder / "metadata.yaml").unlink()
    got = list(messages(folder))
    assert got and _is_subsequence(got, list(messages(r2)))
    w = inspect(folder).warnings
    assert w[0] == f"{folder} has no metadata.yaml: read its .db3 file, as `ros2 bag reindex` would."
    assert WARNING.match(w[1]) and int(WARNING.match(w[1])["n"]) == len(got)
