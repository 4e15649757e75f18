"""What ``label``, ``diff-control`` and ``evaluate`` share for many recordings: the options and
the fleet run (`proprio_logs.fleet.run_fleet`) under one progress bar with its report, an
interrupted job's line included (the commands' dataset jobs: `_datasets`). Thin: the work is in
`proprio_logs.fleet`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.api import check_model_file
from proprio_logs.cli._common import EXIT_INTERRUPTED, err, error, error_line, note, plural
from proprio_logs.cli._extras import need
from proprio_logs.cli._progress import FleetBar
from proprio_logs.errors import OutputError, ProprioLogsError
from proprio_logs.fleet import Status, run_fleet

DATASET_HELP = """Dataset jobs (-o OUT/) run on --workers N local processes or, with --ray,
as Ray tasks: ADDRESS (a cluster), 'auto' (RAY_ADDRESS or a running local
cluster) or 'local' (a throwaway one here); Ray needs the 'fleet' extra.
Ctrl-C stops a job at once and keeps the parts written; the same command
again resumes it, skipping every recording whose part is unchanged."""

FromListOpt = Annotated[
    Path | None,
    typer.Option(
        "--from-list",
        metavar="FILE",
        help="A text file of recordings: a path, folder or glob per line.",
        dir_okay=False,
    ),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        "-j",
        min=1,
        metavar="N",
        help="Local worker processes of a dataset job (default: the cores).",
    ),
]
RayOpt = Annotated[
    str | None,
    typer.Option(
        "--ray",
        metavar="ADDRESS",
        help="Run a dataset job on Ray: an address, 'auto' or 'local' (see above).",
    ),
]


def no_dataset_options(workers: int | None, ray: str | None) -> None:
    """``--workers``/``--ray`` are for dataset jobs; without ``-o OUT/`` they would be ignored."""
    if workers is not None or ray is not None:
        raise OutputError("--workers and --ray run a dataset job: pass -o OUT/ (a folder) for the dataset.")


def check_model(model: Path | None) -> None:
    """A ``-m`` file that is missing or no file is one error before any work, not one per recording."""
    if model is not None:
        check_model_file(model)


def run(spec: Any, paths: list[Path], *, workers: int | None, ray: str | None, force: bool, what: str) -> Any:
    """`run_fleet` under one progress bar on stderr; then each failure and each recording the
    job removed from the dataset as one line; an interrupted job ends here (`interrupted`)."""
    if ray is not None:
        need("ray", "--ray", param="ray")
    with FleetBar(len(paths), what) as bar:
        report = run_fleet(spec, paths, workers=workers, ray=ray, force=force, on_result=bar.update)
    for r in report.failed:
        error(error_line(ProprioLogsError(r.error, param=r.error_param), r.path))
    for gone in report.removed:
        what = (
            f"removed {report.spec.out}/recording={gone.recording}"
            if gone.part
            else f"dropped {gone.recording} from the summary"
        )
        note(f"note: {what} ({gone.why}: {gone.path})")
    if report.cancelled:
        interrupted(report)
    return report


def interrupted(report: Any) -> None:
    """One line for a job Ctrl-C (or SIGTERM) stopped, then exit status 130."""
    n, finished = len(report.results), len(report.results) - len(report.cancelled)
    how = f"{report.count(Status.OK)} done, {report.count(Status.SKIPPED)} unchanged, {len(report.failed)} failed"
    where = f"; {Path(report.spec.out) / 'summary.parquet'} lists the rest as cancelled" if report.spec.out else ""
    err.print(
        f"interrupted: {finished} of {plural(n, 'recording')} finished ({how}){where}. "
        "Run the same command again to resume.",
        highlight=False,
        soft_wrap=True,
    )
    raise typer.Exit(EXIT_INTERRUPTED)


def report_line(report: Any, done: str) -> str:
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
    return f"{done} {plural(n, 'recording')}: {ok} ok, {skipped} skipped (unchanged), {failed} failed{where}"
