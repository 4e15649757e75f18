"""The dataset jobs of ``label``, ``diff-control`` and ``evaluate``: `_fleet.run` and what each
command prints and exits with after it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from proprio_logs.api import check_output, frame_deviation_records, write_deviation_records
from proprio_logs.cli._common import EXIT_ERROR, error_text, note, plural
from proprio_logs.cli._fleet import report_line, run
from proprio_logs.cli._options import emit_json, wrote
from proprio_logs.errors import ProprioLogsError
from proprio_logs.fleet import Command, JobSpec, common_folder_ids


def label_dataset(
    paths: list[Path],
    out_dir: Path,
    *,
    workers: int | None,
    ray: str | None,
    force: bool,
    as_json: bool = False,
    **options: Any,
) -> None:
    """``label`` over many recordings into ``out_dir`` (``--json``: the summary rows); exits 2 if any failed."""
    report = run(
        JobSpec(Command.LABEL, out=out_dir, **options), paths, workers=workers, ray=ray, force=force, what="labelling"
    )
    note(report_line(report, "labelled"))
    if as_json:
        emit_json({"output": str(out_dir), "recordings": report.summary.to_dicts()})
    if report.failed:
        raise typer.Exit(EXIT_ERROR)


def diff_dataset(
    paths: list[Path],
    out_dir: Path,
    *,
    as_json: bool,
    json_file: Path | None,
    csv_out: Path | None,
    workers: int | None,
    ray: str | None,
    force: bool,
    **options: Any,
) -> None:
    """``diff-control`` over many recordings: ``OUT/deviations.parquet`` with a ``recording``
    column (and ``--json``/``--json-file``/``--csv``, `write_deviation_records`' columns and a
    ``path``); exits 2 if any failed, else 1 if any deviation, else 0."""
    for target, name in ((json_file, "json_file"), (csv_out, "csv_out")):
        if target is not None:
            check_output(target, inputs=paths, force=force, param=name)
    report = run(
        JobSpec(Command.DIFF, out=out_dir, **options), paths, workers=workers, ray=ray, force=force, what="checking"
    )
    devs = report.deviations
    records = frame_deviation_records(devs)
    doc = records + failures(report)
    if as_json:
        emit_json(doc)
    write_deviation_records(doc, json_path=json_file)
    write_deviation_records(records, csv_path=csv_out, extra=("path",))
    for target in (json_file, csv_out):
        if target is not None:
            wrote(target)
    total = report.dataset_deviations
    line = (
        report_line(report, "checked")
        + f"; {plural(devs.height, 'deviation')} in {Path(out_dir) / 'deviations.parquet'}"
    )
    if total is not None and total != devs.height:
        line += f" ({total} with the kept recordings')"
    note(line)
    if report.failed:
        raise typer.Exit(EXIT_ERROR)
    if devs.height:
        raise typer.Exit(1)


def failures(report: Any) -> list[dict[str, Any]]:
    """The job's failed inputs as ``--json`` says them: ``{"recording", "path", "error"}``."""
    return [
        {"recording": r.recording, "path": r.path, "error": error_text(ProprioLogsError(r.error, param=r.error_param))}
        for r in report.failed
    ]


def evaluate_many(
    model: Path,
    profile: Any,
    paths: list[Path],
    *,
    out_dir: Path | None,
    workers: int | None,
    ray: str | None,
    force: bool,
) -> tuple[Any, dict[str, Any], list[dict[str, Any]]]:
    """``evaluate`` on many recordings: ``(Evaluation or None, {`predictions_names`: predictions table},
    the failed inputs as `failures` says them)``."""
    report = run(
        JobSpec(Command.EVALUATE, model=model, profile=profile, out=out_dir),
        paths,
        workers=workers,
        ray=ray,
        force=force,
        what="evaluating",
    )
    names = predictions_names([r.path for r in report.results])
    stems = {r.recording: names[str(r.path)] for r in report.results}
    tables = {stems[rid]: df.drop("recording") for rid, df in report.tables.items()}
    if out_dir is not None:
        note(report_line(report, "evaluated"))
    return report.evaluation, tables, failures(report)


def predictions_names(paths: list[Any]) -> dict[str, str]:
    """``evaluate --predictions``' file name per path: its stem, or where two recordings share a stem
    (``day1/run.mcap``, ``day2/run.mcap``) their paths from the common folder (``day1__run``)."""
    stems = [Path(p).stem or "recording" for p in paths]
    clash = {s for s in stems if stems.count(s) > 1}
    ids = common_folder_ids([Path(p) for p in paths]) if clash else []
    return {str(p): (Path(ids[i]).stem if s in clash else s) for i, (p, s) in enumerate(zip(paths, stems))}
