"""Following a recording that is still being written (`open_recording(follow=True)`, `label
--follow`): what arrives is read as it arrives, and the end result equals reading the finished
file; Ctrl-C ends following with what had arrived written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from proprio_logs.errors import ProfileError, UnsupportedFormatError
from proprio_logs.ingest import open_recording
from proprio_logs.ingest.follow import FollowSource
from proprio_logs.writers import RecordingWriter

from ._gen import make_readings, write_readings


def _write_slowly(src: Path, dst: Path, pieces: int, pause_s: float, close: bool) -> None:
    """Append ``src``'s bytes to ``dst`` in pieces, as a logger flushing its file does; without
    ``close`` the last bytes (summary, footer) never come, as when the robot keeps recording."""
    data = src.read_bytes()
    end = len(data) if close else len(data) - 200
    cuts = np.linspace(0, end, pieces + 1).astype(int)
    with dst.open("wb") as f:
        for a, b in zip(cuts[:-1], cuts[1:]):
            f.write(data[a:b])
            f.flush()
            time.sleep(pause_s)


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_readings(tmp_path_factory.mktemp("f") / "whole.mcap", make_readings(3.0), chunk_size=4096)


@pytest.mark.parametrize("close", [True, False])
def test_following_a_growing_file_reads_what_the_finished_file_holds(tmp_path: Path, finished: Path, close: bool) -> None:
    live = tmp_path / "live.mcap"
    live.write_bytes(b"")
    writer = threading.Thread(target=_write_slowly, args=(finished, live, 12, 0.1, close))
    writer.start()
    seen: list[int] = []
    rec = open_recording(live, "pepper", follow=True, idle_s=1.0, progress=lambda done, total: seen.append(done))
    expected = finished.stat().st_size - (0 if close else 200)
    assert live.stat().st_size == expected  # it was still following when the writer's last bytes came
    writer.join()
    whole = open_recording(finished, "pepper")
    for name, s in whole.streams.items():
        got = rec.streams[name]
        if close:
            np.testing.assert_array_equal(got.t_ns, s.t_ns)
            np.testing.assert_array_equal(got.values, s.values)
        else:  # the cut tail's messages may be missing, nothing else
            assert 0 < len(got) <= len(s)
            np.testing.assert_array_equal(got.values, s.values[: len(got)])
    assert rec.annotations.labels[:3] == whole.annotations.labels[:3]
    followed = [w for w in rec.meta.warnings if "still being written" in w]
    assert (followed == []) if close else (len(followed) == 1 and "had not grown for 1 s" in followed[0])
    assert len(seen) >= 1


def test_follow_needs_an_mcap_and_a_profile(tmp_path: Path) -> None:
    bag = tmp_path / "x.bag"
    with RecordingWriter(bag, format="bag") as w:
        w.write("/chatter", "std_msgs/msg/String", 1, {"data": "hi"})
    with pytest.raises(UnsupportedFormatError, match=r"x\.bag is no MCAP file; --follow reads a growing MCAP"):
        FollowSource(bag)
    with pytest.raises(ProfileError, match=r"needs a profile"):
        open_recording(tmp_path / "y.mcap", follow=True)


# `label --follow` end to end: the CLI in a process of its own, as a robot's logger would see it.

SAMPLE = Path(__file__).parents[2] / "sample_logs" / "pepper_interference.mcap"
EXE = str(Path(sys.executable).parent / "proprio-logs")
ENV = {**os.environ, "RERUN_ANALYTICS": "0"}


def _append(dst: Path, data: bytes, pieces: int, pause_s: float) -> None:
    with dst.open("ab") as f:
        for k in range(pieces):
            f.write(data[len(data) * k // pieces : len(data) * (k + 1) // pieces])
            f.flush()
            time.sleep(pause_s)


def test_follow_labels_the_recording_once_its_writer_closes_it(tmp_path: Path) -> None:
    live, out, ref = tmp_path / "live.mcap", tmp_path / "live.labels.parquet", tmp_path / "ref.labels.parquet"
    live.write_bytes(b"")
    data = SAMPLE.read_bytes()
    writer = threading.Thread(target=_append, args=(live, data, 10, 0.3))
    writer.start()
    r = subprocess.run([EXE, "label", str(live), "--follow", "--profile", "pepper", "-o", str(out)],
                       capture_output=True, text=True, env=ENV, timeout=300)
    writer.join()
    assert r.returncode == 0, r.stderr
    assert "still being written" not in r.stderr  # it saw the writer close the file
    assert subprocess.run([EXE, "label", str(SAMPLE), "-o", str(ref)], capture_output=True, env=ENV).returncode == 0
    assert pl.read_parquet(out).equals(pl.read_parquet(ref))


@pytest.mark.parametrize(("sig", "said"), [(signal.SIGINT, "Ctrl-C"), (signal.SIGTERM, "SIGTERM")])
def test_ctrl_c_or_sigterm_ends_following_and_writes_what_arrived(tmp_path: Path, sig: int, said: str) -> None:
    """A scheduler's SIGTERM stops a live labeller as Ctrl-C does: the labels of what arrived are written."""
    live, out = tmp_path / "live.mcap", tmp_path / "live.labels.parquet"
    whole = write_readings(tmp_path / "whole.mcap", make_readings(20.0), chunk_size=16_384)  # a logger's chunks
    data = whole.read_bytes()
    live.write_bytes(data[: len(data) * 2 // 3])  # the robot is still recording
    p = subprocess.Popen([EXE, "label", str(live), "--follow", "--profile", "pepper", "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    time.sleep(8)  # started, read what is there, waiting for more
    assert p.poll() is None
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 0, stderr
    assert f"still being written when following ended ({said})" in " ".join(stderr.split())
    labels = pl.read_parquet(out)
    assert 0 < len(labels) and "agreement" in stdout
