"""Following a recording that is still being written: what arrives is read as it arrives, and
the end result equals reading the finished file."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.errors import ProfileError, UnsupportedFormatError
from proprio_logs.export.bagwriter import RecordingWriter
from proprio_logs.ingest import open_recording
from proprio_logs.ingest.follow import FollowSource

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
    start = time.monotonic()
    seen: list[int] = []
    rec = open_recording(live, "pepper", follow=True, idle_s=1.0, progress=lambda done, total: seen.append(done))
    writer.join()
    assert time.monotonic() - start >= 1.0  # it waited for the writer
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
