"""A real render: the saved .rrd in a headless Rerun viewer (software Vulkan where no GPU)."""

from __future__ import annotations

import importlib.util
import io
import sys
from pathlib import Path

import numpy as np
import pytest

from proprio_logs.export.viewer import save_rrd

from ._rerun_synth import make_deviations, make_frame, make_predictions, make_recording

ROOT = Path(__file__).resolve().parents[2]


def _tool():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("screenshot_tool", ROOT / "tools" / "screenshot.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def tool():  # type: ignore[no-untyped-def]
    """tools/screenshot.py as a module; skips where no Vulkan driver can run the headless viewer."""
    mod = _tool()
    reason = mod.vulkan_missing()
    if reason:
        pytest.skip(f"no Vulkan for the headless viewer: {reason}")
    return mod


@pytest.mark.slow
def test_viewer_renders_the_recording(tool, tmp_path: Path) -> None:
    from PIL import Image

    rec = make_recording(tmp_path / "in.mcap")
    frame = make_frame()
    rrd = save_rrd(tmp_path / "view.rrd", rec, frame, make_predictions(frame), make_deviations())
    try:
        shot = tool.screenshot(rrd, size=(1280, 800), time_s=7.0)
    except tool.ScreenshotUnavailable as e:
        pytest.skip(f"the headless viewer cannot start here: {e}")

    # Every view of the blueprint is there and none reported a problem.
    assert set(shot.views.values()) >= {"StateTimeline", "Tensor", "TimeSeries", "TextLog", "TextDocument"}
    assert "Sensor heatmap: fused attributes × time" in shot.views
    assert "Activity: commanded, predicted, deviations" in shot.views
    assert not any(shot.reports.values()), shot.reports
    assert not shot.errors, shot.errors

    img = np.asarray(Image.open(io.BytesIO(shot.png)).convert("RGB"))
    assert img.shape == (800, 1280, 3)
    # Not blank: many distinct colours and real contrast.
    colours = np.unique(img.reshape(-1, 3)[::7], axis=0)
    assert len(colours) > 500
    assert img.std() > 20
    # The lanes' class colours are drawn (the viewer dims them a little, so compare hue):
    # forward green (0x43A047) and the interference red (0xFF1744).
    flat = img.reshape(-1, 3).astype(float)
    norm = np.linalg.norm(flat, axis=1) + 1e-9
    for rgb in ((0x43, 0xA0, 0x47), (0xFF, 0x17, 0x44)):
        ref = np.array(rgb, dtype=float) / np.linalg.norm(rgb)
        near = ((flat @ ref) / norm > 0.995) & (flat.sum(axis=1) > 150)
        assert near.sum() > 1000, f"colour {rgb} hardly drawn ({near.sum()} px)"


@pytest.mark.slow
def test_spawn_viewer_streams_into_a_running_viewer(tool, tmp_path: Path) -> None:
    """The default `view` path (native viewer) against a headless viewer already on the port."""
    from proprio_logs.export.viewer import spawn_viewer

    rec = make_recording(tmp_path / "in.mcap")
    frame = make_frame()
    try:
        with tool.headless_viewer((1024, 700)) as (client, port):
            spawn_viewer(rec, frame, make_predictions(frame), make_deviations(), port=port)
            state = tool.wait_loaded(client)
            (recording,) = state.recordings
            timelines = {t.name: t for t in recording.timelines}
            assert timelines["time"].time_type == "duration"
            assert timelines["time"].start == 0
            # last IMU reading: 1 µs + 1999 × 10 ms after the start, to the nanosecond
            assert timelines["time"].end == 19_990_001_000
            assert timelines["timestamp"].time_type == "timestamp"
            shot = tool.capture(client, time_s=7.0)
    except tool.ScreenshotUnavailable as e:
        pytest.skip(f"the headless viewer cannot start here: {e}")
    assert "Sensor heatmap: fused attributes × time" in shot.views
    assert not any(shot.reports.values()), shot.reports
