"""Issue 25, items 10 and 11: an error blames the thing to change, once (the flag the user gave or
that a value came from, else the file); under ``--json`` a failure is an error object, never an
empty result; evaluate reports its failures in a line and in its JSON and says what it wrote."""

from __future__ import annotations

import json
from pathlib import Path

from newcomer_cli import MODEL, NAO, SAMPLE, cli, error_lines, one_error


def test_a_profile_taken_from_the_model_blames_the_model(tmp_path: Path) -> None:
    r = cli("label", NAO, "-m", MODEL, "-o", "n.parquet", cwd=tmp_path)
    line = one_error(r, "error: --model: ", "profile 'pepper'", "Pick a model made for this recording's robot.")
    assert "--profile" not in line and line.count(str(NAO)) == 1
    r = cli("label", NAO, "-m", MODEL, "-p", "pepper", "-o", "n.parquet", cwd=tmp_path)
    one_error(r, "error: --profile: ", "Pick the right --profile")  # given: then it is the one to change


def test_a_missing_model_blames_the_flag_not_the_recording(tmp_path: Path) -> None:
    for command in ("label", "diff-control", "view"):
        r = cli(command, SAMPLE, "-m", "nope.onnx", cwd=tmp_path)
        line = one_error(r, "error: --model: Model file nope.onnx does not exist")
        assert str(SAMPLE) not in line and "reading" not in r.stderr, command
    assert list(tmp_path.iterdir()) == []


def test_a_missing_recording_is_named_once(tmp_path: Path) -> None:
    for command in ("info", "label", "diff-control", "fuse"):
        r = cli(command, "nope.mcap", cwd=tmp_path)
        assert one_error(r) == "error: Recording nope.mcap does not exist; check the path.", command


def test_json_failures_are_error_objects(tmp_path: Path) -> None:
    r = cli("diff-control", "nope.mcap", "--json", cwd=tmp_path)
    assert r.returncode == 2 and json.loads(r.stdout) == [
        {"recording": "nope.mcap", "error": "Recording nope.mcap does not exist; check the path."}
    ]
    r = cli("info", "nope.mcap", "--json", cwd=tmp_path)
    assert r.returncode == 2 and json.loads(r.stdout)["error"].startswith("Recording nope.mcap does not exist")
    for args in (("train", SAMPLE, "-p", "pepper", "-o", "m.txt"), ("view", SAMPLE, "-o", "v.txt"), ("simulate", "-o", "r.txt")):
        r = cli(*args, "--json", cwd=tmp_path)
        line = one_error(r)
        assert json.loads(r.stdout) == {"error": line.removeprefix("error: ")}, args


def test_a_dataset_job_lists_its_failures_in_its_json(tmp_path: Path) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)))
    r = cli("diff-control", SAMPLE, bad, "-o", "DEV/", "--workers", "1", "--json", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    doc = json.loads(r.stdout)
    errors = [d for d in doc if "error" in d]
    assert [e["path"] for e in errors] == [str(bad)] and errors[0]["recording"] == "bad.mcap"
    assert all(d["recording"] == "pepper_interference.mcap" for d in doc if "error" not in d) and len(doc) > 1


def test_evaluate_says_its_failures_and_what_it_wrote(tmp_path: Path) -> None:
    r = cli("evaluate", MODEL, SAMPLE, "nope.mcap", "--json", "--plots", "plots", "--predictions", "preds", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "error: 1 of 2 recordings failed; the others are scored below." in error_lines(r.stderr)
    doc = json.loads(r.stdout)
    assert [(f["recording"], f["path"]) for f in doc["failed"]] == [("nope.mcap", str(tmp_path / "nope.mcap"))]
    assert doc["evaluation"]["recordings"][0]["recording"] == SAMPLE.name
    wrote = [ln for ln in r.stderr.splitlines() if ln.startswith("wrote ")]
    assert wrote == [
        "wrote preds: 1 predictions file",
        "wrote plots/pepper-confusion.png",
        "wrote plots/pepper-confusion-core.png",
    ]
    assert all((tmp_path / p).is_file() for p in ("plots/pepper-confusion.png", "plots/pepper-confusion-core.png"))
    r = cli("evaluate", MODEL, "nope.mcap", "--json", cwd=tmp_path)
    assert r.returncode == 2 and json.loads(r.stdout)["evaluation"] is None and len(json.loads(r.stdout)["failed"]) == 1
