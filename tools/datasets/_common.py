"""What every converter shares: label events, the time-ordered MCAP write, splits.json, the CLI.

A converter reads a data set's own files into per-stream arrays, hands them to `write_mcap` (one
ROS 2 MCAP per run through the project's `RecordingWriter`, messages in time order) and ends
with `write_splits`. Labels go on `LABEL_TOPIC` as ``std_msgs/String`` at each change, as the
simulator writes commanded activities, so `profile init` finds them as the annotation.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs._io import atomic_path, check_output
from proprio_logs.errors import InputError, ProprioLogsError
from proprio_logs.writers import RecordingWriter

LABEL_TOPIC = "/activity/commanded"
T0_NS = 1_600_000_000_000_000_000
"""Epoch given to data sets whose clocks start at 0 in every run (2020-09-13 12:26:40 UTC)."""

UNLABELLED = "unlabelled"
"""Label of stretches the data set leaves unannotated: no class of a profile that omits it."""


@dataclass
class Stream:
    """One topic's messages: ``t_ns[i]`` is message i's time, ``make(i)`` its nested dict."""

    topic: str
    msgtype: str
    t_ns: np.ndarray
    make: Callable[[int], dict[str, Any]]


def seconds_to_ns(t_s: np.ndarray, t0_ns: int = T0_NS) -> np.ndarray:
    """int64 ns from seconds since a run's start (rounded to the microsecond the files give)."""
    return t0_ns + np.round(np.asarray(t_s, dtype=np.float64) * 1e6).astype(np.int64) * 1000


def label_stream(t_ns: np.ndarray, labels: Sequence[str]) -> Stream:
    """``/activity/commanded`` with one message at each label change (the first counts)."""
    labels = np.asarray(labels, dtype=object)
    keep = np.ones(len(labels), dtype=bool)
    keep[1:] = labels[1:] != labels[:-1]
    times, texts = np.asarray(t_ns, dtype=np.int64)[keep], labels[keep]
    return Stream(LABEL_TOPIC, "std_msgs/msg/String", times, lambda i: {"data": str(texts[i])})


def imu_message(gyro: np.ndarray, acc: np.ndarray, frame_id: str) -> dict[str, Any]:
    """An Imu without an orientation estimate (zero quaternion, ``orientation_covariance[0] = -1``)."""
    return {
        "header": {"frame_id": frame_id},
        "angular_velocity": {"x": float(gyro[0]), "y": float(gyro[1]), "z": float(gyro[2])},
        "linear_acceleration": {"x": float(acc[0]), "y": float(acc[1]), "z": float(acc[2])},
        "orientation": {"w": 0.0, "x": 0.0, "y": 0.0, "z": 0.0},
        "orientation_covariance": [-1.0] + [0.0] * 8,
    }


def output_file(out_dir: Path, name: str, force: bool) -> Path:
    """``out_dir/name``, refused if it exists without ``force`` (only our outputs are replaced)."""
    return check_output(out_dir / name, force=force, param="out_dir")


def write_mcap(path: Path, streams: Iterable[Stream]) -> int:
    """Write ``streams`` to one ROS 2 MCAP in time order (stable within a time); message count."""
    streams = [s for s in streams if len(s.t_ns)]
    times = np.concatenate([np.asarray(s.t_ns, dtype=np.int64) for s in streams])
    which = np.concatenate([np.full(len(s.t_ns), k) for k, s in enumerate(streams)])
    index = np.concatenate([np.arange(len(s.t_ns)) for s in streams])
    order = np.lexsort((which, times))
    with RecordingWriter(path) as w:
        for j in order:
            s = streams[which[j]]
            w.write(s.topic, s.msgtype, int(times[j]), s.make(int(index[j])))
    print(f"wrote {path}", file=sys.stderr)
    return len(order)


def pick_test(groups: dict[str, list[str]], share: float, seed: int) -> list[str]:
    """About ``share`` of each group's runs for testing (at least one where a group has two or
    more; a lone run stays in training), drawn with ``seed``: whole runs, never part of one."""
    rng = np.random.default_rng(seed)
    test: list[str] = []
    for key in sorted(groups):
        runs = sorted(groups[key])
        k = 0 if len(runs) < 2 else max(1, int(round(share * len(runs))))
        test += sorted(rng.choice(runs, size=k, replace=False).tolist())
    return sorted(test)


def folds_by_run(groups: dict[str, list[str]], n_folds: int, seed: int) -> list[list[str]]:
    """``n_folds`` disjoint test folds of whole runs, each group's runs dealt round-robin after a
    seeded shuffle (the run-wise counterpart of a stratified k-fold)."""
    rng = np.random.default_rng(seed)
    folds: list[list[str]] = [[] for _ in range(n_folds)]
    offset = 0
    for key in sorted(groups):
        runs = rng.permutation(sorted(groups[key])).tolist()
        for k, run in enumerate(runs):
            folds[(offset + k) % n_folds].append(run)
        offset += len(runs)
    return [sorted(f) for f in folds]


def write_splits(out_dir: Path, train: list[str], test: list[str], about: str, force: bool, **extra: Any) -> Path:
    """``out_dir/splits.json``: ``{"train": [...], "test": [...], "about": ..., **extra}`` (MCAP names).

    ``folds`` (in ``extra``) must hold training runs only: cross-validation over them is how a
    method is developed without looking at the test runs."""
    overlap = set(train) & set(test)
    if overlap:
        raise InputError(f"Runs {sorted(overlap)} are in both train and test.")
    outside = sorted({r for fold in extra.get("folds", []) for r in fold} - set(train))
    if outside:
        raise InputError(f"Folds name runs outside the training runs: {outside[:5]}.")
    path = output_file(out_dir, "splits.json", force)
    data = {"train": sorted(train), "test": sorted(test), "about": about, **extra}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {path} ({len(train)} train, {len(test)} test)", file=sys.stderr)
    return path


def _parse(lines: list[str], delimiter: str | None, cols: list[int], width: int) -> np.ndarray:
    """Rows of ``width`` fields as float64[n, len(cols)]; other rows (a cut last line) dropped."""
    rows = []
    for line in lines:
        parts = line.split(delimiter) if delimiter else line.split()
        if len(parts) != width:
            continue
        try:
            rows.append([float(parts[c]) for c in cols])
        except ValueError:
            continue
    return np.asarray(rows, dtype=np.float64).reshape(-1, len(cols))


def read_table(path: Path, columns: int) -> np.ndarray:
    """float64[n, columns] from a whitespace-separated table without header; rows with another
    field count are dropped. `InputError` if the file is missing or keeps no row."""
    if not path.is_file():
        raise InputError(f"Missing data file {path}.", param="source_dir")
    try:
        table = np.loadtxt(path, ndmin=2)
        if table.shape[1] != columns:
            raise ValueError
    except ValueError:
        table = _parse(
            path.read_text(encoding="utf-8", errors="replace").splitlines(), None, list(range(columns)), columns
        )
    if len(table) == 0:
        raise InputError(f"{path} has no row of {columns} numbers.", param="source_dir")
    return table


def read_columns(path: Path, want: Sequence[str], delimiter: str = ",") -> np.ndarray:
    """float64[n, len(want)]: the named numeric columns of a CSV with a header line, in ``want``'s
    order (other columns may hold text). `InputError` naming a missing file or column."""
    if not path.is_file():
        raise InputError(f"Missing data file {path}.", param="source_dir")
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    header = [h.strip() for h in lines[0].split(delimiter)] if lines else []
    missing = [c for c in want if c not in header]
    if missing:
        raise InputError(f"{path} has no column(s) {missing}; its columns are {header}.", param="source_dir")
    table = _parse([ln for ln in lines[1:] if ln.strip()], delimiter, [header.index(c) for c in want], len(header))
    if len(table) == 0:
        raise InputError(f"{path} has no data row.", param="source_dir")
    return table


def main(description: str, convert: Callable[[Path, Path, bool], None], argv: list[str] | None = None) -> int:
    """``prog SOURCE_DIR OUT_DIR [--force]``: convert, or one line on stderr and exit 2."""
    parser = argparse.ArgumentParser(description=description.strip().splitlines()[0])
    parser.add_argument("source_dir", type=Path, help="the data set's files, as fetched")
    parser.add_argument("out_dir", type=Path, help="folder for the MCAPs and splits.json (created)")
    parser.add_argument("--force", action="store_true", help="replace MCAPs and splits.json written before")
    args = parser.parse_args(argv)
    try:
        if not args.source_dir.is_dir():
            raise InputError(f"SOURCE_DIR {args.source_dir} is no folder.", param="source_dir")
        if not args.out_dir.parent.is_dir():
            raise InputError(f"Folder {args.out_dir.parent} of OUT_DIR does not exist.", param="out_dir")
        if args.out_dir.resolve() == args.source_dir.resolve():
            raise InputError("OUT_DIR is SOURCE_DIR; inputs are never overwritten. Choose another folder.")
        args.out_dir.mkdir(exist_ok=True)
        convert(args.source_dir, args.out_dir, args.force)
    except ProprioLogsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0
