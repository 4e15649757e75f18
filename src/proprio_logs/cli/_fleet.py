"""What ``label``, ``diff-control`` and ``evaluate`` share for many recordings: the options, when
``-o`` means a dataset folder, and the fleet run (`proprio_logs.fleet.run_fleet`) under one
progress bar with its report. Thin: the work is in `proprio_logs.fleet`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.cli._common import EXIT_ERROR, as_flag, err
from proprio_logs.cli._options import emit_json, wrote

FromListOpt = Annotated[
    Path | None,
    typer.Option(
        "--from-list",
        help="A text file naming recordings, one path, folder or glob per line (relative to the file's folder).",
        dir_okay=False,
    ),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        "-j",
        min=1,
        help="Worker processes on this machine for a dataset job (default: the number of cores).",
    ),
]
RayOpt = Annotated[
    str | None,
    typer.Option(
        "--ray",
        help="Run a dataset job on Ray: a cluster address, 'auto' (RAY_ADDRESS or a running local cluster) or 'local' (a throwaway one here); needs the 'fleet' extra.",
    ),
]


def wants_dataset(out_arg: str | None, n_inputs: int) -> bool:
    """``-o`` names a dataset folder: it ends with ``/``, is an existing folder (not a rosbag2
    bag), or there are several inputs."""
    if out_arg is None:
        return False
    ends = out_arg.endswith(("/", os.sep))
    return (
        ends or (os.path.isdir(out_arg) and not os.path.isfile(os.path.join(out_arg, "metadata.yaml"))) or n_inputs > 1
    )


def no_dataset_options(workers: int | None, ray: str | None) -> None:
    """``--workers``/``--ray`` are for dataset jobs; without ``-o OUT/`` they would be ignored."""
    if workers is not None or ray is not None:
        from proprio_logs.errors import OutputError

        raise OutputError("--workers and --ray run a dataset job: pass -o OUT/ (a folder) for the dataset.")


def run(spec: Any, paths: list[Path], *, workers: int | None, ray: str | None, force: bool, what: str) -> Any:
    """`run_fleet` under one progress bar on stderr; then each failure and each recording the
    job removed from the dataset as one line."""
    from proprio_logs.fleet import FleetProgress, run_fleet

    with FleetProgress(err, len(paths), what) as bar:
        report = run_fleet(spec, paths, workers=workers, ray=ray, force=force, on_result=bar.update)
    from rich.markup import escape

    from proprio_logs.errors import ProprioLogsError

    for r in report.failed:
        text = as_flag(ProprioLogsError(r.error, param=r.error_param))
        err.print(f"[bold red]error:[/] {r.path}: {escape(text)}", highlight=False, soft_wrap=True)
    for gone in report.removed:
        what = (
            f"removed {report.spec.out}/recording={gone.recording}"
            if gone.part
            else f"dropped {gone.recording} from the summary"
        )
        err.print(
            f"[yellow]note:[/] {escape(what)} ({escape(gone.why)}: {escape(str(gone.path))})",
            highlight=False,
            soft_wrap=True,
        )
    return report


def report_line(report: Any, done: str) -> str:
    from proprio_logs.fleet import Status

    n, ok, skipped, failed = (
        len(report.results),
        report.count(Status.OK),
        report.count(Status.SKIPPED),
        len(report.failed),
    )
    kept = f", with {report.kept} kept from earlier jobs" if report.kept else ""
    where = (
        f"; wrote {report.spec.out} (summary: {Path(report.spec.out) / 'summary.parquet'}{kept})"
        if report.spec.out
        else ""
    )
    return f"{done} {n} recording(s): {ok} ok, {skipped} skipped (unchanged), {failed} failed{where}"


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
    from proprio_logs.fleet import Command, JobSpec

    report = run(
        JobSpec(Command.LABEL, out=out_dir, **options), paths, workers=workers, ray=ray, force=force, what="labelling"
    )
    err.print(report_line(report, "labelled"), highlight=False, soft_wrap=True)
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
    from proprio_logs._io import check_output
    from proprio_logs.export.tables import frame_deviation_records, write_deviation_records
    from proprio_logs.fleet import Command, JobSpec

    for target, name in ((json_file, "json_file"), (csv_out, "csv_out")):
        if target is not None:
            check_output(target, inputs=paths, force=force, param=name)
    report = run(
        JobSpec(Command.DIFF, out=out_dir, **options), paths, workers=workers, ray=ray, force=force, what="checking"
    )
    devs = report.deviations
    records = frame_deviation_records(devs)
    if as_json:
        emit_json(records)
    write_deviation_records(records, json_path=json_file, csv_path=csv_out, extra=("path",))
    for target in (json_file, csv_out):
        if target is not None:
            wrote(target)
    total = report.dataset_deviations
    line = report_line(report, "checked") + f"; {devs.height} deviation(s) in {Path(out_dir) / 'deviations.parquet'}"
    if total is not None and total != devs.height:
        line += f" ({total} with the kept recordings')"
    err.print(line, highlight=False, soft_wrap=True)
    if report.failed:
        raise typer.Exit(EXIT_ERROR)
    if devs.height:
        raise typer.Exit(1)


def evaluate_many(
    model: Path,
    profile: Any,
    paths: list[Path],
    *,
    out_dir: Path | None,
    workers: int | None,
    ray: str | None,
    force: bool,
) -> tuple[Any, dict[str, Any], int]:
    """``evaluate`` on many recordings: ``(Evaluation or None, {file stem: predictions table}, failed)``."""
    from proprio_logs.fleet import Command, JobSpec

    report = run(
        JobSpec(Command.EVALUATE, model=model, profile=profile, out=out_dir),
        paths,
        workers=workers,
        ray=ray,
        force=force,
        what="evaluating",
    )
    stems = {r.recording: Path(r.path).stem or "recording" for r in report.results}
    tables = {stems[rid]: df.drop("recording") for rid, df in report.tables.items()}
    if out_dir is not None:
        err.print(report_line(report, "evaluated"), highlight=False, soft_wrap=True)
    return report.evaluation, tables, len(report.failed)
