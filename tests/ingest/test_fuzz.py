"""Damaged recordings never escape as a traceback: each read succeeds or raises ProprioLogsError."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from proprio_logs.errors import ProprioLogsError
from proprio_logs.ingest import inspect, open_recording

from ._gen import ext_for, make_readings, write_readings

FORMATS = ["mcap-ros2", "mcap-ros1", "mcap-json", "mcap-protobuf", "bag"]


@pytest.fixture(scope="module")
def originals(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    r = make_readings(seconds=0.5, seed=3)
    out = {}
    for fmt in FORMATS:
        p = write_readings(tmp_path_factory.mktemp(fmt) / f"rec{ext_for(fmt)}", r, fmt, compression="none") \
            if fmt.startswith("mcap") else write_readings(tmp_path_factory.mktemp(fmt) / f"rec{ext_for(fmt)}", r, fmt)
        out[fmt] = p.read_bytes()
    return out


def _read_all(path: Path) -> None:
    inspect(path)
    open_recording(path, "pepper")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    fmt=st.sampled_from(FORMATS),
    cut=st.floats(0.0, 1.0),
    flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(0, 255)), max_size=4),
)
@example(fmt="bag", cut=0.5, flips=[(0.1342602610990458, 0)])  # a connection type 'sensor_msgs\x00JointState'
def test_damaged_files_fail_cleanly(tmp_path_factory, originals, fmt, cut, flips):
    data = bytearray(originals[fmt])
    for where, byte in flips:
        data[min(int(where * len(data)), len(data) - 1)] = byte
    data = data[: max(1, int(cut * len(data)))] if cut < 1.0 else data
    path = tmp_path_factory.mktemp("fuzz") / f"damaged{ext_for(fmt)}"
    path.write_bytes(bytes(data))
    try:
        _read_all(path)
    except ProprioLogsError as e:
        assert str(e) and "\n" not in str(e).strip()
