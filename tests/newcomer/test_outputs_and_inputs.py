"""Issue 25, items 4 and 9: one rule for every command's outputs (the extension decides the format,
or the path is refused before any work, in label's words) and for several inputs (a folder ``-o``
is made; a bad input is reported and the others go on; exit status 2)."""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl
import pytest
from newcomer_cli import MODEL, NAO, SAMPLE, cli, error_lines, one_error

from proprio_logs.fusion import read_frame


@pytest.mark.parametrize(
    ("args", "out", "expected"),
    [
        (("fuse", SAMPLE, "-o", "x.csv"), "x.csv", ".parquet or a folder"),
        (("view", SAMPLE, "-o", "x.parquet"), "x.parquet", ".rrd"),
        (("train", SAMPLE, "-p", "pepper", "-o", "m.txt"), "m.txt", ".onnx"),
        (("label", SAMPLE, "-o", "x.txt"), "x.txt", ".parquet, .csv, .mcap, .bag or a rosbag2 folder"),
        (("simulate", "-o", "run.txt", "--duration", "1"), "run.txt", ".mcap, .bag or no extension"),
        (("simulate", "-o", "run.bag", "--format", "mcap-ros2", "--duration", "1"), "run.bag", ".mcap"),
        (("profile", "init", SAMPLE, "-o", "p.txt"), "p.txt", ".toml"),
        (("label", SAMPLE, "--segments", "-m", MODEL, "-o", "s.txt"), "s.txt", ".parquet, .csv or a folder"),
    ],
    ids=["fuse", "view", "train", "label", "simulate", "simulate-format", "profile-init", "segments"],
)
def test_an_extension_that_is_no_format_is_refused_before_any_work(
    tmp_path: Path, args: tuple, out: str, expected: str
) -> None:
    r = cli(*args, cwd=tmp_path)
    suffix = Path(out).suffix
    one_error(r, f"--output: Output {out} has extension '{suffix}'; expected {expected}")
    assert list(tmp_path.iterdir()) == []
    assert "reading" not in r.stderr and "fusing" not in r.stderr


@pytest.mark.slow
def test_simulate_takes_the_format_from_the_extension(tmp_path: Path) -> None:
    from proprio_logs.ingest import open_recording

    r = cli("simulate", "-o", "run.bag", "--duration", "1.5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "run.bag").read_bytes().startswith(b"#ROSBAG V2.0")
    assert open_recording(tmp_path / "run.bag", "pepper").meta.format == "bag"


def test_fuse_makes_the_folder_label_would(tmp_path: Path) -> None:
    r = cli("fuse", SAMPLE, NAO, "-o", "new/", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "new").iterdir()) == ["nao_script.parquet", "pepper_interference.parquet"]
    assert read_frame(tmp_path / "new" / "nao_script.parquet").profile_name == "nao"
    r = cli("fuse", SAMPLE, NAO, "-o", "x.parquet", cwd=tmp_path)  # several inputs and a file's name: no folder x.parquet/
    one_error(r, "--output: With 2 recordings the output is a folder, and x.parquet names a file", "--one-file")
    assert not (tmp_path / "x.parquet").exists()


def test_fuse_goes_on_past_a_bad_input(tmp_path: Path) -> None:
    (tmp_path / "dir").mkdir()
    r = cli("fuse", SAMPLE, "nope.mcap", "-o", "dir/", "--json", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert [p.name for p in (tmp_path / "dir").iterdir()] == ["pepper_interference.parquet"]
    lines = error_lines(r.stderr)
    assert lines == ["error: Recording nope.mcap does not exist; check the path.", "error: 1 of 2 recordings failed; the others were written."]
    doc = json.loads(r.stdout)
    assert doc["outputs"] == ["dir/pepper_interference.parquet"]
    assert doc["recordings"][1] == {"recording": "nope.mcap", "error": "Recording nope.mcap does not exist; check the path."}


def test_fuse_one_file_keeps_the_good_inputs(tmp_path: Path) -> None:
    r = cli("fuse", SAMPLE, "nope.mcap", "--one-file", "-o", "all.parquet", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert pl.read_parquet(tmp_path / "all.parquet")["recording"].unique().to_list() == [str(SAMPLE)]


def test_info_shows_the_good_input_after_a_bad_one(tmp_path: Path) -> None:
    r = cli("info", "nope.mcap", SAMPLE, cwd=tmp_path)
    assert r.returncode == 2
    assert "/joint_states" in r.stdout and str(SAMPLE) in r.stdout
    assert error_lines(r.stderr)[0] == "error: Recording nope.mcap does not exist; check the path."
    r = cli("info", "nope.mcap", SAMPLE, "--json", cwd=tmp_path)
    bad, good = json.loads(r.stdout)
    assert r.returncode == 2 and bad["recording"] == "nope.mcap" and "does not exist" in bad["error"]
    assert good["path"] == str(SAMPLE) and good["profile"] == "pepper"


def test_warnings_name_the_recording_one_way_in_every_command(tmp_path: Path) -> None:
    """Item 6: the sample's warning has the same prefix, the path as given, in label, fuse, view."""
    said = set()
    for args in (("label", SAMPLE, "-o", "l.parquet"), ("fuse", SAMPLE, "-o", "f.parquet"), ("view", SAMPLE, "-o", "v.rrd")):
        r = cli(*args, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        said |= {ln.split(": ")[1] for ln in r.stderr.splitlines() if ln.startswith("warning:")}
    assert said <= {str(SAMPLE)}, said


def test_evaluate_predictions_of_recordings_sharing_a_name_are_kept_apart(tmp_path: Path) -> None:
    for day in ("day1", "day2"):
        (tmp_path / day).mkdir()
        (tmp_path / day / SAMPLE.name).write_bytes(SAMPLE.read_bytes())
    for extra in ((), ("--compare", str(MODEL))):  # the dataset path and the in-process one
        out = tmp_path / f"pred{len(extra)}"
        r = cli("evaluate", MODEL, "day1", "day2", "--predictions", out.name, *extra, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        names = sorted(p.name for p in out.iterdir())
        assert names == ["day1__pepper_interference.predictions.parquet", "day2__pepper_interference.predictions.parquet"]
    r = cli("evaluate", MODEL, "day1", "--predictions", "one", cwd=tmp_path)
    assert [p.name for p in (tmp_path / "one").iterdir()] == ["pepper_interference.predictions.parquet"]
