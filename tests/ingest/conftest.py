"""Fixtures: generated recordings written by `RecordingWriter` (the real writers)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ._gen import Readings, make_readings, write_readings


@pytest.fixture(scope="session")
def readings() -> Readings:
    return make_readings()


@pytest.fixture(scope="session")
def pepper_mcap(tmp_path_factory: pytest.TempPathFactory, readings: Readings) -> Path:
    return write_readings(tmp_path_factory.mktemp("gen") / "pepper.mcap", readings)
