"""Issue 25, item 2: an optional extra that is not installed is one line naming the extra and the
``pip install`` that adds it, before any work (no recording read, nothing written), never "a bug".
The real console script runs with the library hidden as on the README's basic install."""

from __future__ import annotations

from pathlib import Path

import pytest
from newcomer_cli import MODEL, SAMPLE, cli, one_error


@pytest.mark.parametrize(
    ("hide", "args", "extra"),
    [
        ("torch", ("train", SAMPLE, "--profile", "pepper", "-o", "m.onnx"), "train"),
        ("torch", ("train", SAMPLE, "--profile", "pepper", "--kind", "lda-prefix", "-o", "s.onnx"), "train"),
        ("torch", ("evaluate", MODEL, SAMPLE, "--ablation", "--train", SAMPLE), "train"),
        ("mujoco", ("simulate", "-o", "run.mcap", "--duration", "1"), "sim"),
        ("matplotlib", ("evaluate", MODEL, SAMPLE, "--plots", "plots"), "plots"),
        ("ray", ("label", SAMPLE, "-o", "OUT/", "--ray", "local"), "fleet"),
    ],
    ids=["train", "train-segment", "ablation", "simulate", "plots", "ray"],
)
def test_a_missing_extra_is_one_line_before_any_work(tmp_path: Path, hide: str, args: tuple, extra: str) -> None:
    r = cli(*args, cwd=tmp_path, hide=[hide])
    line = one_error(r, f"'{extra}' extra", f"pip install 'proprio-logs[{extra}]'")
    assert hide in line
    assert "fusing" not in r.stderr and "reading" not in r.stderr and "labelling" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hide-site"]  # nothing written, no folder made


def test_the_hidden_library_is_really_missing_and_the_rest_works(tmp_path: Path) -> None:
    """The shim hides only what it is told: labelling (no torch needed) still runs with torch hidden."""
    r = cli("label", SAMPLE, "-o", "x.parquet", "--no-physical", cwd=tmp_path, hide=["torch"])
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x.parquet").is_file()
    probe = cli("train", SAMPLE, "--profile", "pepper", "-o", "m.txt", cwd=tmp_path)  # torch there: the next check speaks
    one_error(probe, "--output: Output m.txt has extension '.txt'; expected .onnx")


def test_an_unforeseen_import_of_an_extra_is_still_its_install_line(tmp_path: Path) -> None:
    """A missing extra that no check before the work caught is not "a bug" either."""
    from proprio_logs.cli._extras import missing_extra

    err = ModuleNotFoundError("No module named 'torch.nn'", name="torch.nn")
    assert missing_extra(err) == "this needs the 'train' extra (torch); install it with: pip install 'proprio-logs[train]'."
    assert missing_extra(ModuleNotFoundError("No module named 'yaml'", name="yaml")) is None
