"""Issue 25, item 14: plurals, ``-q``, ``--profile`` completion, ``evaluate --truth``, no blank
stderr line after a dataset job, label's table title on one line (the ``t_s`` column:
`test_labels_t_s`)."""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl
from newcomer_cli import MODEL, SAMPLE, cli, one_error


def test_one_is_singular(tmp_path: Path) -> None:
    r = cli("evaluate", MODEL, SAMPLE, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert ", 1 recording, coverage" in r.stdout
    r = cli("diff-control", SAMPLE, cwd=tmp_path, COLUMNS="200")
    assert r.returncode == 1 and "pepper_interference.mcap: 1 deviation (s from recording start)" in r.stdout


def test_quiet_keeps_errors_and_warnings_only(tmp_path: Path) -> None:
    loud = cli("label", SAMPLE, "-o", "a.parquet", cwd=tmp_path)
    quiet = cli("label", SAMPLE, "-o", "b.parquet", "-q", cwd=tmp_path)
    assert loud.returncode == quiet.returncode == 0, quiet.stderr
    assert "wrote a.parquet" in loud.stderr and "model: " in loud.stderr
    assert [ln for ln in quiet.stderr.splitlines() if not ln.startswith("warning:")] == []
    assert quiet.stdout == loud.stdout.replace("a.parquet", "b.parquet")  # the results stay
    r = cli("label", "nope.mcap", "--quiet", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.startswith("error: Recording nope.mcap does not exist")
    for command in ("info", "fuse", "view", "diff-control", "train", "evaluate", "simulate", "profile init"):
        assert "-q, --quiet" in cli(*command.split(), "--help", cwd=tmp_path, COLUMNS="80").stdout, command


def test_profile_names_complete(tmp_path: Path) -> None:
    (tmp_path / "my_robot.toml").write_text("")
    (tmp_path / "notes.txt").write_text("")
    got = {}
    for words in ("proprio-logs label --profile pe", "proprio-logs train -p ", "proprio-logs info --profile my"):
        r = cli(
            cwd=tmp_path,
            _PROPRIO_LOGS_COMPLETE="complete_bash",
            COMP_WORDS=words,
            COMP_CWORD=str(len(words.split()) - (0 if words.endswith(" ") else 1)),
        )
        got[words] = r.stdout.split()
    assert got["proprio-logs label --profile pe"] == ["pepper"]
    assert {"nao", "pepper", "my_robot.toml"} <= set(got["proprio-logs train -p "]) and "notes.txt" not in got["proprio-logs train -p "]
    assert got["proprio-logs info --profile my"] == ["my_robot.toml"]


def test_evaluate_scores_against_another_annotation_topic(tmp_path: Path) -> None:
    """The interference sample is commanded forward while dragged backward: against the
    simulator's ground truth the backward steps exist, against the command they do not."""
    command = json.loads(cli("evaluate", MODEL, SAMPLE, "--json", cwd=tmp_path).stdout)
    truth = json.loads(cli("evaluate", MODEL, SAMPLE, "--truth", "/ground_truth/activity", "--json", cwd=tmp_path).stdout)
    assert command["truth"] == "/activity/commanded" and truth["truth"] == "/ground_truth/activity"
    n = {d["truth"]: d["evaluation"]["all"]["per_class_n"] for d in (command, truth)}
    assert n["/activity/commanded"]["backward"] == 0 and n["/ground_truth/activity"]["backward"] > 0
    r = cli("evaluate", MODEL, SAMPLE, "--truth", "/nope", cwd=tmp_path)
    assert r.returncode == 2 and "error:" in r.stderr and "Traceback" not in r.stderr


def test_a_dataset_job_leaves_no_blank_line(tmp_path: Path) -> None:
    r = cli("label", SAMPLE, "-o", "OUT/", "--workers", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "" not in r.stderr.splitlines(), repr(r.stderr)
    assert r.stderr.splitlines()[-1].startswith("labelled 1 recording: 1 ok")


def test_label_title_is_one_line_at_80_columns(tmp_path: Path) -> None:
    r = cli("label", SAMPLE, "-o", "l.parquet", cwd=tmp_path, COLUMNS="80")
    assert r.returncode == 0, r.stderr
    assert "pepper_interference.mcap: predicted activity" in r.stdout.splitlines()


def test_the_readmes_first_command_warns_of_nothing(tmp_path: Path) -> None:
    """The shipped sample with the shipped model: a user's first run has no warning to puzzle over."""
    sample = tmp_path / SAMPLE.name
    sample.write_bytes(SAMPLE.read_bytes())
    r = cli("label", sample.name, "--force", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote pepper_interference.labels.parquet" in r.stderr
    assert [ln for ln in r.stderr.splitlines() if ln.startswith("warning")] == []


def test_a_warning_names_its_recording_once_the_same_way_in_every_command(tmp_path: Path) -> None:
    (tmp_path / "t.mcap").write_bytes(SAMPLE.read_bytes()[:90_000])
    for args in (("label", "-o", "l.parquet"), ("fuse", "-o", "f.parquet"), ("view", "-o", "v.rrd")):
        r = cli(args[0], "t.mcap", *args[1:], cwd=tmp_path)
        warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
        assert any(ln.startswith("warning: t.mcap is truncated") for ln in warnings), (args, r.stderr)
        assert not any(ln.startswith("warning: t.mcap: t.mcap") for ln in warnings), (args, r.stderr)


def test_a_wheeled_robot_without_a_body_model_is_told_how_to_fit_one(tmp_path: Path) -> None:
    """The classifier-only path says so (issue 23 point 6), and its advice is a command that exists."""
    models = tmp_path / "models"
    models.mkdir()
    (models / MODEL.name).write_bytes(MODEL.read_bytes())  # the classifier, no pepper-body.onnx beside it
    r = cli("diff-control", SAMPLE, cwd=tmp_path, PROPRIO_LOGS_MODELS=str(models), COLUMNS="200")
    assert r.returncode in (0, 1), r.stderr
    said = " ".join(r.stderr.split())
    assert "no body model for profile 'pepper': the physical cross-check is skipped" in said
    assert "proprio-logs train --kind body" in said
    with_body = cli("diff-control", SAMPLE, cwd=tmp_path, COLUMNS="200")
    assert with_body.returncode == 1 and "no body model" not in with_body.stderr + with_body.stdout
    assert "interference" in with_body.stdout  # the body model's check found the drag


def test_diff_control_body_works_for_a_dataset_too(tmp_path: Path) -> None:
    body = MODEL.parent / "pepper-body.onnx"
    r = cli("diff-control", SAMPLE, "--body", body, "-o", "OUT", cwd=tmp_path)
    assert r.returncode == 1, r.stderr  # a deviation
    devs = pl.read_parquet(tmp_path / "OUT" / "deviations.parquet")
    assert "interference" in devs["kind"].to_list()
    for bad, says in ((tmp_path / "nope.onnx", "cannot read the body model"), (MODEL, "not a body model")):
        r = cli("diff-control", SAMPLE, "--body", bad, "-o", "OUT2", cwd=tmp_path)
        one_error(r, "--body", says)
        assert not (tmp_path / "OUT2").exists()


def test_train_refuses_a_window_for_a_kind_without_one(tmp_path: Path) -> None:
    for kind in ("body", "lda-prefix"):
        r = cli("train", SAMPLE, "--kind", kind, "--profile", "pepper", "--window-s", "2", "-o", "m.onnx", cwd=tmp_path)
        one_error(r, "--window-s", f"--kind {kind} reads no window")
        assert not (tmp_path / "m.onnx").exists()


def test_diff_control_help_names_every_registered_deviation_kind(tmp_path: Path) -> None:
    from proprio_logs.api import DEVIATION_KINDS

    said = " ".join(cli("diff-control", "--help", cwd=tmp_path, COLUMNS="80").stdout.split())
    assert DEVIATION_KINDS and all(k in said for k in DEVIATION_KINDS), said
