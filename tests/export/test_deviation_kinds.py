"""A deviation kind added through the registry reaches the viewer and the terminal unchanged elsewhere."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from proprio_logs.analyze import kinds
from proprio_logs.cli import _diff_report
from proprio_logs.export.viewer import save_rrd
from proprio_logs.types import Deviation

from ._rerun_synth import T0, make_frame, make_predictions, make_recording, read_rrd

TOY = kinds.DeviationKind("toy-slip", "a toy kind for the registry test", 0x12345678, "green")


@pytest.fixture
def toy() -> Iterator[str]:
    name = kinds.register(TOY)
    yield name
    del kinds.DEVIATION_KINDS[name]


def test_registered_kinds_have_distinct_colours() -> None:
    ks = list(kinds.DEVIATION_KINDS.values())
    assert {"interference", "ignored-command", "stalled", "disagreement"} <= {k.name for k in ks}
    assert len({k.rgba for k in ks}) == len(ks)
    assert kinds.kind_of("disagreement: left").name == "disagreement"
    assert kinds.kind_of("never-registered") is kinds.UNREGISTERED


def test_a_name_is_registered_once() -> None:
    with pytest.raises(ValueError, match="registered already"):
        kinds.register(kinds.DeviationKind("stalled", "again", 0, "red"))


def test_toy_kind_coloured_in_the_rrd_and_the_table(toy: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    rec = make_recording(tmp_path / "in.mcap")
    frame = make_frame()
    dev = Deviation(T0 + 2_000_000_000, T0 + 3_000_000_000, "forward", "forward", 0.9, toy)
    out = save_rrd(tmp_path / "out.rrd", rec, frame, make_predictions(frame), [dev])
    config = read_rrd(out)["/activity/deviation"]["static"]
    colours = [v for k, v in config.items() if k.endswith(":colors")]
    assert colours and colours[0] == [TOY.rgba]

    from rich.console import Console

    console = Console(record=True, width=200, force_terminal=True, color_system="standard")
    _diff_report.out, saved = console, _diff_report.out
    try:
        _diff_report._print_deviations(tmp_path / "in.mcap", [dev], T0)
    finally:
        _diff_report.out = saved
    text = console.export_text(styles=True)
    assert "toy-slip" in text and "\x1b[32m" in text  # rich's "green"
