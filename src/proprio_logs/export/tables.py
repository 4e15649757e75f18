"""Predictions and deviations as tables: Parquet (polars) or CSV, chosen by the file's extension.

Columns of a predictions table (every column: docs/outputs.md): ``t_ns`` (int64 ns), ``t_s``
(seconds from the recording's start, as the console tables count), ``predicted``, ``confidence``, one
``p_<class>`` per class (float32, null on invalid steps), ``commanded`` (null without
annotations), ``valid``, ``edge`` (a centred model's step at the recording's edges, labelled from a padded
window). The model name and class list go into the Parquet file metadata too.
Invalid steps are nulls, not NaN: polars and pyarrow count a NaN as a value (``null_count``,
``drop_nulls``, ``mean`` would all include it), a null as missing.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pyarrow.parquet as pq

from proprio_logs._io import atomic_path, check_output
from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.types import Deviation, Predictions

TABLE_SUFFIXES = (".parquet", ".csv")
_META_KEY = "proprio_logs.predictions"


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise OutputError(
            f"Output {path} has extension {path.suffix or '(none)'!r}; expected one of "
            f"{', '.join(TABLE_SUFFIXES)}. Rename the output.",
            param="output",
        )
    return suffix


def write_table(df: pl.DataFrame, path: Path, *, metadata: dict[str, str] | None = None) -> Path:
    """Write ``df`` to ``path`` (.parquet or .csv) atomically; returns ``path``."""
    path = Path(path)
    suffix = _suffix(path)
    with atomic_path(path) as tmp:
        if suffix == ".parquet":
            _write_parquet(df, tmp, metadata or {})
        else:
            df.write_csv(tmp)
    return path


def _write_parquet(df: pl.DataFrame, tmp: Path, metadata: dict[str, str]) -> None:
    table = df.to_arrow()
    if metadata:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
    pq.write_table(table, tmp)


def write_predictions(
    pred: Predictions, path: Path, *, inputs: Iterable[Path] = (), force: bool = False, t0_ns: int | None = None
) -> Path:
    """Write per-step predictions to ``path`` (.parquet or .csv), never over an input; ``t0_ns``:
    the recording's start, which ``t_s`` counts from (`predictions_frame`).

    Raises `OutputError` for another extension, an existing file without ``force``, or an input.
    """
    path = Path(path)
    _suffix(path)
    check_output(path, inputs=inputs, force=force)
    return write_table(predictions_frame(pred, t0_ns), path, metadata=predictions_metadata(pred))


def predictions_metadata(pred: Predictions) -> dict[str, str]:
    """The Parquet file metadata of a predictions table: its class list and model name."""
    return {_META_KEY: json.dumps({"classes": list(pred.classes), "model": pred.model})}


def predictions_frame(pred: Predictions, t0_ns: int | None = None) -> pl.DataFrame:
    """`Predictions.to_polars` with null instead of NaN where a step has no probability, and
    ``t_s`` after ``t_ns``: seconds from ``t0_ns`` (the recording's start; None: the first step)."""
    df = pred.to_polars()
    t0 = t0_ns if t0_ns is not None else (int(pred.t_ns[0]) if len(pred) else 0)
    t_s = ((pl.col("t_ns") - t0).cast(pl.Float64) / 1e9).alias("t_s")
    df = df.with_columns(pl.col(pl.Float32, pl.Float64).fill_nan(None))
    return df.select("t_ns", t_s, pl.all().exclude("t_ns"))


def read_predictions(path: Path) -> Predictions:
    """Read a table written by `write_predictions` back into `Predictions`.

    Raises `RecordingError` if the file lacks the columns a predictions table has.
    """
    path = Path(path)
    suffix = _suffix(path)
    try:
        df = pl.read_parquet(path) if suffix == ".parquet" else pl.read_csv(path, infer_schema_length=None)
    except (OSError, pl.exceptions.PolarsError) as err:
        raise RecordingError(f"Cannot read predictions table {path}: {err}") from err
    classes = tuple(c[2:] for c in df.columns if c.startswith("p_"))
    model = ""
    if suffix == ".parquet":
        raw = (pq.read_schema(path).metadata or {}).get(_META_KEY.encode())
        if raw:
            meta = json.loads(raw)
            classes, model = tuple(meta["classes"]), meta.get("model", "")
    return predictions_from_frame(df, classes, model, source=str(path))


def predictions_from_frame(
    df: pl.DataFrame, classes: tuple[str, ...], model: str = "", *, source: str = "table"
) -> Predictions:
    """`Predictions` from the columns of a predictions table (``t_ns``, ``p_<class>``, ``valid``,
    ``commanded``); `RecordingError` naming ``source`` if some are missing."""
    missing = [c for c in ("t_ns", "valid", "commanded") if c not in df.columns]
    if missing or not classes:
        raise RecordingError(
            f"{source} is no predictions table: missing columns {missing or ['p_<class>']}. "
            "Write one with `proprio-logs label`."
        )
    commanded = df["commanded"].cast(pl.Utf8).to_list()
    return Predictions(
        t_ns=df["t_ns"].to_numpy().astype(np.int64),
        classes=classes,
        proba=df.select(pl.col([f"p_{c}" for c in classes]).cast(pl.Float32).fill_null(float("nan"))).to_numpy(),
        valid=df["valid"].to_numpy().astype(bool),
        commanded=None if all(c is None for c in commanded) else tuple(commanded),
        model=model,
        edge=df["edge"].to_numpy().astype(bool) if "edge" in df.columns else None,
    )


DEVIATION_COLUMNS: dict[str, Any] = {
    "recording": pl.Utf8,
    "start_ns": pl.Int64,
    "end_ns": pl.Int64,
    "start_s": pl.Float64,
    "end_s": pl.Float64,
    "duration_s": pl.Float64,
    "commanded": pl.Utf8,
    "observed": pl.Utf8,
    "observed_sequence": pl.Utf8,
    "confidence": pl.Float64,
    "kind": pl.Utf8,
}


def deviations_frame(deviations: Iterable[Deviation], *, recording: str = "", t0_ns: int = 0) -> pl.DataFrame:
    """`deviation_records` as a table (CSV, Parquet): the same columns as the JSON, with
    ``observed_sequence`` joined as ``"a>b>c"`` and a NaN confidence as null."""
    return _records_frame(deviation_records(deviations, recording=recording, t0_ns=t0_ns))


def _records_frame(records: Iterable[dict], extra: Iterable[str] = ()) -> pl.DataFrame:
    rows = [{**r, "observed_sequence": ">".join(r["observed_sequence"])} for r in records]
    return pl.DataFrame(rows, schema={**DEVIATION_COLUMNS, **dict.fromkeys(extra, pl.Utf8)})


def write_deviation_records(
    records: list[dict], *, json_path: Path | None = None, csv_path: Path | None = None, extra: Iterable[str] = ()
) -> None:
    """`deviation_records` of one or many recordings, atomically: as the JSON list ``diff-control
    --json`` prints (``json_path``) and as `deviations_frame`'s CSV (``csv_path``), whatever the
    paths' extensions.

    ``extra``: names of further string columns the records carry, after `DEVIATION_COLUMNS` in
    the CSV (a dataset job's ``path``, the recording's file beside its id in ``recording``); the
    JSON has every key of the records, in their order. Without ``extra`` the CSV has exactly
    `DEVIATION_COLUMNS`."""
    if json_path is not None:
        with atomic_path(json_path) as tmp:
            tmp.write_text(json.dumps(records, indent=2) + "\n")
    if csv_path is not None:
        with atomic_path(csv_path) as tmp:
            _records_frame(records, extra).write_csv(tmp)


def frame_deviation_records(df: pl.DataFrame) -> list[dict]:
    """The records back from a `deviations_frame` table (a dataset's ``deviations.parquet``):
    `deviation_records`' dicts, ``observed_sequence`` a list again, any further columns kept."""
    return [
        {**r, "observed_sequence": r["observed_sequence"].split(">") if r["observed_sequence"] else []}
        for r in df.to_dicts()
    ]


def deviation_records(deviations: Iterable[Deviation], *, recording: str, t0_ns: int) -> list[dict]:
    """The deviations as JSON-ready dicts (``diff-control --json``): ``recording, start_ns, end_ns,
    start_s, end_s`` (seconds from ``t0_ns``, the recording's start), ``duration_s, commanded,
    observed, observed_sequence`` (a list), ``confidence`` (None for NaN) and ``kind``."""
    return [
        {
            "recording": recording,
            "start_ns": d.start_ns,
            "end_ns": d.end_ns,
            "start_s": (d.start_ns - t0_ns) / 1e9,
            "end_s": (d.end_ns - t0_ns) / 1e9,
            "duration_s": d.duration_s,
            "commanded": d.commanded,
            "observed": d.observed,
            "observed_sequence": list(d.observed_sequence),
            "confidence": None if d.confidence != d.confidence else d.confidence,
            "kind": d.kind,
        }
        for d in deviations
    ]
