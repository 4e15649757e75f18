"""The README's Python example runs as written, on a shipped sample with the shipped model, and
gives what the CLI gives on the same file."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).parents[1]


def _readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    m = re.search(r"## In Python\n.*?```python\n(.*?)```", text, re.S)
    assert m, "README.md has an '## In Python' section with a python example"
    return m.group(1)


def test_readme_python_example_runs(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    code = _readme_example().replace('"run.rrd"', repr(str(tmp_path / "run.rrd")))
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 (the project's own README)
    assert (tmp_path / "run.rrd").stat().st_size > 10_000
    res, devs = scope["res"], scope["devs"]
    assert res.summary().agreement > 0.9
    assert any(d.kind == "interference" for d in devs.deviations)  # the drag in the sample


def test_front_door_matches_the_file_level_functions() -> None:
    import proprio_logs as pl
    from proprio_logs.api import diff_control_file as diff_control

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    rec = pl.open_recording(sample)
    assert rec.meta.profile is not None and rec.meta.profile.name == "pepper"
    res = pl.label(rec)
    devs = pl.diff_control(rec, res)
    ref = diff_control(sample)
    np.testing.assert_array_equal(res.predictions.proba, ref.label.predictions.proba)
    assert [(d.start_ns, d.end_ns, d.kind) for d in devs.deviations] == [(d.start_ns, d.end_ns, d.kind) for d in ref.deviations]
    assert set(pl.__all__) >= {"open_recording", "fuse", "label", "diff_control", "save_rrd", "train", "evaluate"}
    assert pl.fuse(rec).df.equals(res.frame.df)


def test_load_view_is_what_diff_control_and_fuse_give(tmp_path, monkeypatch) -> None:
    """`view`'s one call: labels and deviations as diff-control finds them; with labels=False or
    without a shipped model, sensors and heatmap only, and the warning says why."""
    import proprio_logs as pl
    from proprio_logs.api import diff_control_file as diff_control
    from proprio_logs.api import load_view

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    shown = load_view(sample)
    ref = diff_control(sample)
    assert shown.predictions is not None
    np.testing.assert_array_equal(shown.predictions.proba, ref.label.predictions.proba)
    assert [(d.start_ns, d.kind) for d in shown.deviations] == [(d.start_ns, d.kind) for d in ref.deviations] != []
    bare = load_view(sample, labels=False)
    assert bare.predictions is None and bare.deviations == [] and bare.frame.df.equals(pl.fuse(pl.open_recording(sample)).df)
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(tmp_path))
    fallback = load_view(sample)
    assert fallback.predictions is None and fallback.layers()[1].df.equals(bare.frame.df)
    assert fallback.warnings[0].startswith("showing sensors and heatmap only: No shipped default model for profile 'pepper'")
