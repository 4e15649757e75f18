"""The committed sample_logs/ read back, match their profiles and stay small."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from proprio_logs.fusion.labels import labels_on_grid
from proprio_logs.ingest import open_recording, read_labels
from proprio_logs.profiles import load_profile

SAMPLE_LOGS = Path(__file__).resolve().parents[2] / "sample_logs"
FILES = {
    "pepper_script.mcap": "pepper",
    "pepper_interference.mcap": "pepper",
    "pepper_skipped_command.mcap": "pepper",
    "nao_script.mcap": "nao",
}


def test_sample_logs_are_small_and_described() -> None:
    total = sum(p.stat().st_size for p in SAMPLE_LOGS.iterdir())
    assert total < 15e6
    readme = (SAMPLE_LOGS / "README.md").read_text(encoding="utf-8")
    for name in FILES:
        assert (SAMPLE_LOGS / name).is_file()
        assert f"`{name}`" in readme


@pytest.mark.parametrize("name", list(FILES))
def test_sample_log_matches_its_profile(name: str) -> None:
    profile = load_profile(FILES[name])
    rec = open_recording(SAMPLE_LOGS / name)
    assert set(rec.streams) == {s.name for s in profile.sensors}
    for s in profile.sensors:
        assert rec.streams[s.name].fields == s.raw_fields
    assert set(rec.annotations.labels) <= set(profile.classes)
    if "script" in name:
        assert set(rec.annotations.labels) == set(profile.classes)


def test_skipped_command_sample_has_a_corrupted_label() -> None:
    path = SAMPLE_LOGS / "pepper_skipped_command.mcap"
    cmd = read_labels(path, "/activity/commanded")
    truth = read_labels(path, "/ground_truth/activity")
    commanded = labels_on_grid(cmd, truth.t_ns)
    actual = np.asarray(truth.labels, dtype=object)
    # Whole seconds where the annotation names a move but the body stands: the ignored commands.
    wrong = (commanded != "standing") & (actual == "standing")
    assert wrong.sum() > 100  # two ignored moves of 7 s and 12 s at 10 Hz, minus ramps
