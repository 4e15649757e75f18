"""The one front door (`proprio_logs.api`): the README's Python example runs as written, on a
shipped sample with the shipped model; one read of the file serves every call; the path-level
calls the CLI and the fleet make are the object-level ones on that read."""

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


def test_one_read_gives_the_profile_streams_and_the_extras_every_call_takes(monkeypatch) -> None:
    """`open_recording` is the one read: the profile's sensors in ``streams``, the wheels the
    physical check needs in ``extras``; label, diff_control and fuse take that object and never
    open the file again."""
    import proprio_logs as pl
    import proprio_logs.ingest.recording as reading
    from proprio_logs.analyze.physical import WHEEL_STREAMS

    reads = []
    read = reading.read_source
    monkeypatch.setattr(reading, "read_source", lambda *a, **k: reads.append(k["path"]) or read(*a, **k))
    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    rec = pl.open_recording(sample)
    assert rec.meta.profile is not None and rec.meta.profile.name == "pepper"
    assert set(rec.streams) == {s.name for s in rec.meta.profile.sensors}
    assert set(rec.extras) == set(WHEEL_STREAMS)
    res = pl.label(rec)
    devs = pl.diff_control(rec, res)
    assert pl.fuse(rec).df.equals(res.frame.df)
    assert reads == [sample]
    assert devs.physical and devs.deviations[0].kind == "interference"
    assert set(pl.__all__) >= {"open_recording", "fuse", "label", "diff_control", "save_rrd", "train", "evaluate"}


def test_without_its_extras_a_recording_is_labelled_alike_and_not_physically_checked() -> None:
    from proprio_logs import api

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    bare = api.open_recording(sample, extras=False)
    assert bare.extras == {}
    res = api.diff_control(bare)
    np.testing.assert_array_equal(res.label.predictions.proba, api.label(api.open_recording(sample)).predictions.proba)
    assert res.physical is None  # no wheels were read: the check cannot run


def test_the_path_level_calls_open_and_run_the_object_level_ones() -> None:
    """`label_file` and `diff_control_file`, which the CLI and the fleet call, are the object-level
    calls on what `open_recording` gives (the model loaded before the file is read)."""
    from proprio_logs import api

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    rec = api.open_recording(sample)
    ref = api.diff_control(rec)
    lc = api.label_file(sample)
    got = api.diff_control_file(sample)
    np.testing.assert_array_equal(lc.label.predictions.proba, ref.label.predictions.proba)
    assert [(d.start_ns, d.end_ns, d.kind) for d in got.deviations] == [(d.start_ns, d.end_ns, d.kind) for d in ref.deviations]
    assert [(d.start_ns, d.kind) for d in lc.deviations() or []] == [(d.start_ns, d.kind) for d in ref.deviations]
    assert lc.label.t0_ns == rec.meta.start_ns


def test_load_view_is_what_diff_control_and_fuse_give(tmp_path, monkeypatch) -> None:
    """`view`'s one call: labels and deviations as diff-control finds them; with labels=False or
    without a shipped model, sensors and heatmap only, and the warning says why."""
    import proprio_logs as pl
    from proprio_logs.api import diff_control_file, load_view

    sample = ROOT / "sample_logs" / "pepper_interference.mcap"
    shown = load_view(sample)
    ref = diff_control_file(sample)
    assert shown.predictions is not None
    np.testing.assert_array_equal(shown.predictions.proba, ref.label.predictions.proba)
    assert [(d.start_ns, d.kind) for d in shown.deviations] == [(d.start_ns, d.kind) for d in ref.deviations] != []
    bare = load_view(sample, labels=False)
    assert bare.predictions is None and bare.deviations == [] and bare.frame.df.equals(pl.fuse(pl.open_recording(sample)).df)
    monkeypatch.setenv("PROPRIO_LOGS_MODELS", str(tmp_path))
    fallback = load_view(sample)
    assert fallback.predictions is None and fallback.layers()[1].df.equals(bare.frame.df)
    assert fallback.warnings[0].startswith("showing sensors and heatmap only: No shipped default model for profile 'pepper'")
