"""One renderer for profiles: a drafted profile (comments and all) and a profile built in code
both render through `render_document`, and each loads back as the profile it was."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np

from proprio_logs.ingest.profile_draft import draft
from proprio_logs.profiles import load_profile, loads_profile, parse_profile, render_profile
from proprio_logs.profiles.render import profile_document, render_document, table_lines
from proprio_logs.writers import RecordingWriter

T0 = 1_700_000_000_000_000_000
PLAN = ("stand up", "walk", "stand up", "walk")


def write_run(path: Path, seed: int, seconds_each: float = 8.0) -> Path:
    """A 100 Hz IMU (fast: averaged and summarised per step), 10 Hz wheel speeds, a label per stretch."""
    rng = np.random.default_rng(seed)
    with RecordingWriter(path) as w:
        for k, label in enumerate(PLAN):
            w.write("/activity/commanded", "std_msgs/msg/String", T0 + int(k * seconds_each * 1e9), {"data": label})
        level = {"walk": 1.0, "stand up": 0.2}
        for t in np.arange(0.0, seconds_each * len(PLAN), 0.01):
            ns = T0 + int(t * 1e9) + 1000
            lv = level[PLAN[int(t // seconds_each)]]
            w.write("/imu", "sensor_msgs/msg/Imu", ns, {
                "angular_velocity": dict(zip("xyz", lv + rng.normal(0, 0.1, 3))),
                "linear_acceleration": dict(zip("xyz", [0.0, 0.0, 9.8] + rng.normal(0, 0.2 * lv, 3)))})
            if round(t * 100) % 10 == 0:
                w.write("/wheels", "sensor_msgs/msg/JointState", ns, {
                    "name": ["left", "right"], "velocity": lv + rng.normal(0, 0.05, 2)})
    return path


def test_a_drafted_profile_keeps_its_comments_and_loads_back_equal(tmp_path: Path) -> None:
    d = draft([write_run(tmp_path / f"run{k}.mcap", k) for k in range(2)])
    lines = d.text.splitlines()
    assert lines[0].startswith("# Starting profile drafted by `proprio-logs profile init ")
    assert f"# {d.rate_rule}" in lines and "# topics:" in lines  # why the grid is what it is, each topic's fate
    assert '# "stand up" = [0.0, 0.0, 0.0]' in lines and "# walk = [0.0, 0.0, 0.0]" in lines
    assert any(x.startswith('# resample = "mean": ') for x in lines) and any(x.startswith("# summary: ") for x in lines)
    assert "outputs = [" in lines  # an IMU's outputs one a line
    drafted = parse_profile(tomllib.loads(d.text), source="draft")
    assert drafted.classes == ("stand up", "walk") and {s.resample for s in drafted.sensors} == {"mean", "interp"}
    assert any(s.summary is not None for s in drafted.sensors)
    again = loads_profile(render_profile(drafted))
    assert again.hash == drafted.hash and again.sensors == drafted.sensors
    # the commented [twist] the draft leaves to fill in loads as it stands, once uncommented
    filled = d.text.replace("# [twist]", "[twist]").replace('# "stand up" =', '"stand up" =').replace("# walk =", "walk =")
    assert dict(loads_profile(filled).twist) == {"stand up": (0.0, 0.0, 0.0), "walk": (0.0, 0.0, 0.0)}


def test_a_profile_built_in_code_renders_and_loads_back_equal() -> None:
    p = load_profile("pepper")
    edited = dataclasses.replace(p, classes=(*p.classes, "stand up"), twist=(("stand up", (0.0, 0.0, 1.0)),))
    text = render_profile(edited)
    assert '"stand up" = [0.0, 0.0, 1.0]' in text.splitlines()  # a key TOML cannot spell bare is quoted
    assert loads_profile(text).hash == edited.hash
    assert render_document(profile_document(edited)) == text


def test_render_document_comments_and_notes() -> None:
    doc = {"name": "x", "annotation": {"topic": "/a", "field": "data"}, "sensors": [{"name": "s"}]}
    text = render_document(doc, comments=["a  topic\nnamed oddly"], notes=[["why", *table_lines("[twist]", {"go": [1.0]})]])
    assert text == (
        '# a topic named oddly\nname = "x"\n\n[annotation]\ntopic = "/a"\nfield = "data"\n\n'
        '# why\n# [twist]\n# go = [1.0]\n\n[[sensors]]\nname = "s"\n'
    )
