"""`proprio-logs fuse` end to end on real MCAP files."""

from __future__ import annotations

import polars as pl
import pytest
from fusion.synth import pepper_like, script_annotations, write_mcap  # tests/fusion (tests/ is on sys.path)
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.fusion import read_frame, read_frames
from proprio_logs.profiles import load_profile

runner = CliRunner()


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    d = tmp_path_factory.mktemp("recs")
    p = load_profile("pepper")
    return [write_mcap(pepper_like(p, 8.0, seed=s, annotations=script_annotations(8.0)), p, d / f"run{s}.mcap")
            for s in (1, 2)]


def test_fuse_one_recording(recordings, tmp_path) -> None:
    out = tmp_path / "one.parquet"
    r = runner.invoke(app, ["fuse", str(recordings[0]), "-o", str(out), "--rate", "5"])
    assert r.exit_code == 0, r.output
    f = read_frame(out)
    assert f.profile_name == "pepper" and f.rate_hz == 5.0 and len(f) == 40 and f.valid.all()
    assert "run1.mcap" in r.output and "wrote" in r.output
    r2 = runner.invoke(app, ["fuse", str(recordings[0]), "-o", str(out)])
    assert r2.exit_code == 2 and "exists; pass --force to replace it." in r2.output


def test_fuse_many_to_a_folder_or_one_file(recordings, tmp_path) -> None:
    r = runner.invoke(app, ["fuse", *map(str, recordings), "-o", str(tmp_path), "--profile", "pepper"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.glob("*.parquet")) == ["run1.parquet", "run2.parquet"]
    one = tmp_path / "all.parquet"
    r = runner.invoke(app, ["fuse", *map(str, recordings), "-o", str(one), "--one-file"])
    assert r.exit_code == 0, r.output
    assert pl.read_parquet(one)["recording"].unique().sort().to_list() == sorted(map(str, recordings))
    assert [f.source for f in read_frames(one)] == list(map(str, recordings))


def test_fuse_names_outputs_as_label_does(recordings, tmp_path) -> None:
    """One naming rule (`proprio_logs._io.output_targets`): a folder gets ``<rec>.parquet`` even
    for one recording (this was an "exists" error before), and two inputs of one name are refused."""
    r = runner.invoke(app, ["fuse", str(recordings[0]), "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert read_frame(tmp_path / "run1.parquet").source == str(recordings[0])
    twin = tmp_path / "twin"
    twin.mkdir()
    (twin / "run1.mcap").write_bytes(recordings[0].read_bytes())
    out = tmp_path / "out"
    out.mkdir()
    r = runner.invoke(app, ["fuse", str(recordings[0]), str(twin / "run1.mcap"), "-o", str(out)])
    assert r.exit_code == 2 and r.stderr.startswith("error: --output: Recordings would share the output name(s) ['run1.parquet']")


def test_fuse_errors_are_one_line(recordings, tmp_path) -> None:
    r = runner.invoke(app, ["fuse", *map(str, recordings), "-o", str(tmp_path / "x.parquet")])
    assert r.exit_code == 2
    assert r.stderr.startswith("error: --output: With 2 recordings the output is a folder, and ")  # not a folder x.parquet/
    assert "or pass --one-file" in r.stderr and "Traceback" not in r.output and not (tmp_path / "x.parquet").exists()
    r = runner.invoke(app, ["fuse", str(recordings[0]), "-o", str(recordings[0]), "--force"])
    assert r.exit_code == 2 and "has extension '.mcap'; expected .parquet" in r.output  # an input is never a fused frame
    r = runner.invoke(app, ["fuse", str(recordings[0]), "-o", str(tmp_path / "n.parquet"), "--profile", "nao"])
    assert r.exit_code == 2 and "has no topic /imu/torso" in r.output


def test_fuse_without_output_writes_beside_each_recording(recordings, tmp_path) -> None:
    """As label does: ``run1.mcap`` gives ``run1.parquet`` beside it; ``--one-file`` needs a name."""
    d = tmp_path / "recs"
    d.mkdir()
    recs = [d / p.name for p in recordings]
    for src, dst in zip(recordings, recs):
        dst.write_bytes(src.read_bytes())
    r = runner.invoke(app, ["fuse", *map(str, recs)])
    assert r.exit_code == 0, r.output
    assert [read_frame(d / f"run{s}.parquet").source for s in (1, 2)] == list(map(str, recs))
    r = runner.invoke(app, ["fuse", *map(str, recs)])
    assert r.exit_code == 2 and "exists; pass --force to replace it." in r.output
    r = runner.invoke(app, ["fuse", *map(str, recs), "--one-file"])
    assert r.exit_code == 2 and r.stderr.startswith("error: --one-file writes one file: name it with -o")
