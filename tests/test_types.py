"""The data between stages (`proprio_logs.types`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from proprio_logs.types import RecordingMeta


def test_seconds_count_from_the_recordings_start_even_at_zero() -> None:
    """A simulator's clock starts at 0 ns: that is a start, not a missing one."""
    steps = np.array([2_000_000_000, 2_100_000_000], dtype=np.int64)
    assert RecordingMeta(Path("sim.mcap"), "mcap", start_ns=0).origin_ns(steps) == 0
    assert RecordingMeta(Path("a.mcap"), "mcap", start_ns=5).origin_ns(steps) == 5
    assert RecordingMeta(Path("b.mcap"), "mcap").origin_ns(steps) == 2_000_000_000
    assert RecordingMeta(Path("c.mcap"), "mcap").origin_ns(steps[:0]) == 0
