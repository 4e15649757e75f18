"""Packaging promises: labelling needs no torch, --help loads no heavy library, errors are one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app

HEAVY = ("torch", "rerun", "onnxruntime", "mujoco")


ROOT = Path(__file__).parents[1]


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport sys; print(' '.join(sys.modules))"],
        check=True, capture_output=True, text=True,
    ).stdout.split()
    return {m.split(".")[0] for m in out}


def test_help_imports_no_heavy_library():
    loaded = _modules_after("from proprio_logs.cli import app")
    assert not loaded & set(HEAVY), loaded & set(HEAVY)


def test_labelling_and_viewing_do_not_import_torch():
    loaded = _modules_after(
        "import proprio_logs.ingest, proprio_logs.fusion, proprio_logs.learn, "
        "proprio_logs.analyze.label, proprio_logs.export.rerun, proprio_logs.export.tables"
    )
    assert "torch" not in loaded
    assert "onnxruntime" in loaded or "rerun" in loaded  # the imports above did real work


def test_every_command_is_registered():
    names = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    assert {"info", "profile", "simulate", "fuse", "train", "evaluate", "label", "diff-control", "view"} <= names


def test_missing_file_is_one_line_and_exit_2(tmp_path):
    result = CliRunner().invoke(app, ["info", str(tmp_path / "nope.mcap")])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "nope.mcap" in lines[0], result.output


def test_unexpected_errors_are_one_line_not_a_traceback(monkeypatch, tmp_path):
    import proprio_logs.cli.info as info_cli

    def boom(*a, **k):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(info_cli, "recording_summary", boom)
    monkeypatch.delenv("PROPRIO_LOGS_DEBUG", raising=False)
    rec = tmp_path / "r.mcap"
    rec.write_bytes(b"")
    result = CliRunner().invoke(app, ["info", str(rec)])
    assert result.exit_code == 2, (info_cli, result.output)
    assert "unexpected ZeroDivisionError: division by zero. This is a bug in proprio-logs" in result.output
    assert "Traceback" not in result.output


@pytest.mark.slow
def test_a_wheel_install_finds_the_shipped_models(tmp_path):
    """Built as a wheel and installed (not editable), the package still finds models/: they
    travel as data files to <prefix>/share/proprio-logs/models."""
    import sysconfig
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    if not (root / "models" / "pepper.onnx").is_file():
        pytest.skip("no shipped models")
    whl_dir, env = tmp_path / "whl", tmp_path / "env"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(root),
                    "-w", str(whl_dir)], check=True, capture_output=True)
    (wheel,) = whl_dir.glob("proprio_logs-*.whl")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True)
    py = env / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index",
                    str(wheel)], check=True, capture_output=True)
    deps = sysconfig.get_path("purelib")  # numpy, onnxruntime... from this environment, not the editable package
    code = ("import proprio_logs.learn.defaults as d; print(d.default_model_path('pepper')); "
            "import proprio_logs; print(proprio_logs.__file__)")
    out = subprocess.run([str(py), "-c", code], check=True, capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": deps, "PATH": "/usr/bin:/bin"}).stdout.split()
    assert out[0] == str(env / "share" / "proprio-logs" / "models" / "pepper.onnx")
    assert out[1].startswith(str(env)) and Path(out[0]).read_bytes() == (root / "models" / "pepper.onnx").read_bytes()


def test_labelling_a_recording_imports_no_training_library():
    """torch and scikit-learn are training's; labelling a sample end to end loads neither."""
    loaded = _modules_after(
        "from proprio_logs.api import label_file; "
        f"label_file(__import__('pathlib').Path({str(ROOT / 'sample_logs' / 'pepper_interference.mcap')!r}))"
    )
    assert not {"torch", "sklearn"} & loaded
    assert "onnxruntime" in loaded  # it did label
