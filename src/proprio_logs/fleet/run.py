"""The fleet's front door: one job over many recordings, resumable, written as a dataset."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from proprio_logs.errors import InputError, OutputError
from proprio_logs.fleet.dataset import DEVIATIONS, part_path, read_part_meta, summary_frame, write_summary
from proprio_logs.fleet.ids import common_folder_ids, recording_ids
from proprio_logs.fleet.resume import fingerprint, reusable
from proprio_logs.fleet.runner import OnResult, run_local, run_ray
from proprio_logs.fleet.spec import Command, JobResult, JobSpec, RecordingInput, Status


@dataclass(frozen=True)
class FleetReport:
    """A finished job: every recording's result (input order) and the summary table.

    ``tables``: per recording id, the rows its part holds (evaluate and diff-control keep them;
    skipped recordings' are read back from their parts). ``deviations`` (diff-control): all of
    them with a ``recording`` column. ``evaluation`` (evaluate): per recording and pooled.
    """

    spec: JobSpec
    results: list[JobResult]
    summary: pl.DataFrame
    tables: dict[str, pl.DataFrame] = field(default_factory=dict)
    deviations: pl.DataFrame | None = None
    evaluation: Any = None

    def count(self, status: Status) -> int:
        return sum(r.status == status for r in self.results)

    @property
    def failed(self) -> list[JobResult]:
        return [r for r in self.results if r.status == Status.ERROR]


def prepare(paths: Sequence[Path], *, dataset: bool = True) -> list[RecordingInput]:
    """Absolute paths, ids and fingerprints for the recordings (see `recording_ids`,
    `fingerprint`). Two paths with one id are an `InputError` for a dataset; a job kept in
    memory tells them apart by their common folder instead (`common_folder_ids`)."""
    try:
        ids = recording_ids(paths)
    except InputError:
        if dataset:
            raise
        ids = common_folder_ids(paths)
    return [RecordingInput(Path(os.path.abspath(p)), i, *fingerprint(Path(p))) for p, i in zip(paths, ids)]


def _check_out(spec: JobSpec, recs: Sequence[RecordingInput]) -> None:
    """``spec.out`` is a folder (made here) and holds no other command's parts for these ids."""
    out = Path(spec.out)  # type: ignore[arg-type]
    if out.exists() and not out.is_dir():
        raise OutputError(f"Output {out} is a file; the dataset of many recordings needs a folder (end -o with '/').")
    if (out / "metadata.yaml").is_file():
        raise OutputError(f"Output {out} is a rosbag2 folder; write the dataset into another folder.")
    out.mkdir(parents=True, exist_ok=True)
    for rec in recs:
        meta = read_part_meta(part_path(out, rec.id))
        other = (meta or {}).get("options", {}).get("command")
        if other is not None and other != spec.command.value:
            raise OutputError(
                f"Folder {out} holds a '{other}' dataset; write the '{spec.command.value}' one into another folder."
            )


def run_fleet(
    spec: JobSpec,
    paths: Sequence[Path],
    *,
    workers: int | None = None,
    ray: str | None = None,
    force: bool = False,
    on_result: OnResult | None = None,
) -> FleetReport:
    """Run ``spec`` over ``paths`` (see `proprio_logs.fleet.inputs.expand_inputs`), each once.

    With ``spec.out``: recordings whose part was made from the same input, model and options are
    ``skipped`` (``force`` redoes them); the others are written as parts, then the summary
    (and for diff-control ``deviations.parquet``). ``workers``: local processes (default
    ``os.cpu_count()``); ``ray``: a Ray address, ``auto`` or ``local`` instead.
    Raises `OutputError` (bad dataset folder) or `FleetError` (Ray) before any work; a recording
    that fails is an ``error`` result, never an exception.
    """
    recs = prepare(paths, dataset=spec.out is not None)
    if spec.out is not None:
        _check_out(spec, recs)
    done: dict[str, JobResult] = {}
    todo: list[RecordingInput] = []
    for rec in recs:
        r = None if force else reusable(spec, rec)
        if r is None:
            todo.append(rec)
        else:
            done[rec.id] = r
            if on_result:
                on_result(r)
    if todo:
        if ray is not None:
            ran = run_ray(spec, todo, address=ray, workers=workers, on_result=on_result)
        else:
            ran = run_local(spec, todo, workers=workers, on_result=on_result)
        done.update((r.recording, r) for r in ran)
    results = [done[r.id] for r in recs]
    tables = _tables(spec, results)
    summary = (
        write_summary(spec.out, (r.row() for r in results)) if spec.out else summary_frame(r.row() for r in results)
    )
    report = FleetReport(spec, results, summary, tables)
    if spec.command == Command.DIFF:
        report = _with_deviations(report)
    elif spec.command == Command.EVALUATE:
        report = _with_evaluation(report)
    return report


def _tables(spec: JobSpec, results: list[JobResult]) -> dict[str, pl.DataFrame]:
    if spec.command == Command.LABEL:
        return {}
    out: dict[str, pl.DataFrame] = {}
    for r in results:
        if r.status == Status.OK and r.table is not None:
            out[r.recording] = r.table.select(
                pl.lit(r.recording, pl.Utf8).alias("recording"), pl.all().exclude("recording")
            )
        elif r.status == Status.SKIPPED and spec.out is not None:
            out[r.recording] = pl.read_parquet(part_path(spec.out, r.recording))
    return out


def _with_deviations(report: FleetReport) -> FleetReport:
    from dataclasses import replace

    from proprio_logs.export.tables import deviations_frame, write_table

    empty = deviations_frame([]).with_columns(pl.lit(None, pl.Utf8).alias("path"))
    devs = pl.concat([empty, *report.tables.values()], how="diagonal_relaxed")
    if report.spec.out is not None:
        write_table(devs, Path(report.spec.out) / DEVIATIONS)
    return replace(report, deviations=devs)


def _with_evaluation(report: FleetReport) -> FleetReport:
    """Per recording and pooled scores (`evaluate_predictions`) over the recordings that have predictions."""
    from dataclasses import replace

    from proprio_logs.export.tables import predictions_from_frame
    from proprio_logs.learn.evaluate import evaluate_predictions

    if not report.tables:
        return report
    name = Path(report.spec.model).name if report.spec.model else ""
    preds, near = [], []
    for rid, df in report.tables.items():
        classes = tuple(c[2:] for c in df.columns if c.startswith("p_"))
        preds.append(predictions_from_frame(df, classes, name, source=rid))
        near.append(df["near_transition"].to_numpy())
    return replace(report, evaluation=evaluate_predictions(preds, near, names=list(report.tables), model=name))
