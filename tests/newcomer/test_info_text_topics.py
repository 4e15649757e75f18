"""Issue 25, item 12: ``info`` shows annotation values only for an annotation topic (the
profile's, or without a profile one named for commands or activities); any other text topic,
such as ``/chatter`` or a ``/rosout``-like log, is a row of the topic table with its count."""

from __future__ import annotations

import json
from pathlib import Path

from newcomer_cli import cli

from proprio_logs.writers import RecordingWriter

T0 = 1_700_000_000_000_000_000


def _recording(path: Path, annotation: str | None, labels: int = 30) -> Path:
    with RecordingWriter(path) as w:
        for i in range(100):
            t = T0 + i * 100_000_000
            w.write("/joint_states", "sensor_msgs/msg/JointState", t, {"name": ["a"], "position": [0.01 * i]})
            w.write("/chatter", "std_msgs/msg/String", t, {"data": f"hello world {i}"})
            if annotation is not None:
                w.write(annotation, "std_msgs/msg/String", t, {"data": f"move_{i * labels // 100}"})
    return path


def test_a_text_topic_is_counted_not_listed(tmp_path: Path) -> None:
    rec = _recording(tmp_path / "talk.mcap", None)
    r = cli("info", rec, cwd=tmp_path, COLUMNS="120")
    assert r.returncode == 0, r.stderr
    assert "hello world" not in r.stdout and "annotations on" not in r.stdout
    assert "/chatter" in r.stdout and " 100 " in r.stdout  # its row: the count
    assert len(r.stdout.splitlines()) < 20
    doc = json.loads(cli("info", rec, "--json", cwd=tmp_path).stdout)
    assert doc["annotations"] == {} and doc["annotation_topic"] is None


def test_an_annotation_topic_is_listed_and_a_long_list_cut(tmp_path: Path) -> None:
    rec = _recording(tmp_path / "run.mcap", "/activity/commanded")
    r = cli("info", rec, cwd=tmp_path, COLUMNS="120")
    assert r.returncode == 0, r.stderr
    assert "annotations on /activity/commanded" in r.stdout and "hello world" not in r.stdout
    rows = [ln for ln in r.stdout.splitlines() if "move_" in ln]
    assert len(rows) == 20 and "(10 more labels)" in r.stdout
    doc = json.loads(cli("info", rec, "--json", cwd=tmp_path).stdout)
    assert len(doc["annotations"]) == 30 and doc["annotation_topic"] == "/activity/commanded"  # JSON keeps them all
