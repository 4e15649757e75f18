"""UR3 CobotOps: a UR3 arm's joint currents, speeds and temperatures at ~1 Hz with fault flags.

Source: the UCI data set 963 (doi:10.24432/C5J891), copied with its ``;``-separated CSV into
https://github.com/SparkyWolf1/python_industrial_automation_homeworks, commit
779fce04b1f1685cdf868e378c5ebac81c11ab19, file ``DatasetsTesting/Robot_Data/dataset_02052023.csv``
(7,409 rows, 2022-10-26). Licence: CC BY 4.0 (UCI). Authors: M. Tyrovolas, K. Aliev,
D. Antonelli, C. Stylios (University of Ioannina / Politecnico di Torino), "UR3 CobotOps", UCI
Machine Learning Repository, 2024.

Columns: ``Num; Timestamp`` (ISO, UTC, ~1 s apart); ``Current_J0..5`` (A), ``Temperature_T0``
and ``Temperature_J1..5`` (deg C), ``Speed_J0..5`` (rad/s), ``Tool_current`` (A), ``cycle `` (the
pick-and-place cycle counter), ``Robot_ProtectiveStop`` and ``grip_lost`` (True/False), decimal
commas. 54 rows carry a cycle and a flag but no readings: they are left out (the label holds).

Written per cycle ``run_KKK_cycle_CCC.mcap`` (a new run where the counter changes or the clock
jumps by more than 5 s; the counter restarts once, 233 -> 224): ``/joint_states``
(``sensor_msgs/JointState``, the six UR joint names, velocity = speeds, effort = currents, no
position), ``/joint_temperatures`` and ``/gripper/current`` (``std_msgs/Float64MultiArray``),
``/activity/commanded``: ``protective_stop`` where that flag is set (3 rows set both flags),
else ``grip_lost``, else ``normal``; shares of the rows 3.8 %, 3.3 %, 93.0 %.

Published method: none found with a classification figure on a stated split (the UCI page lists
no baseline). Our split: the recording is one day of consecutive cycles, so whole cycles in time
order, the first 70 % of runs for training and the last 30 % for testing (no random cycle
assignment: neighbouring cycles share temperatures and wear); ``folds``: 5 contiguous blocks of
the training runs for a blocked cross-validation.

    .venv/bin/python tools/datasets/ur3_cobotops.py /work/data/ur3_cobotops/raw /work/data/ur3_cobotops/mcap
"""

from __future__ import annotations

import csv
import sys
from datetime import datetime
from pathlib import Path

import numpy as np

from proprio_logs.errors import InputError

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import Stream, label_stream, main, output_file, write_mcap, write_splits  # noqa: E402

JOINTS = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
CURRENTS = [f"Current_J{k}" for k in range(6)]
SPEEDS = [f"Speed_J{k}" for k in range(6)]
TEMPERATURES = ["Temperature_T0"] + [f"Temperature_J{k}" for k in range(1, 6)]
NUMERIC = CURRENTS + SPEEDS + TEMPERATURES + ["Tool_current"]
GAP_S = 5.0


def find_csv(source: Path) -> Path:
    """The data set's CSV: ``dataset_02052023.csv`` or the only ``*.csv`` of ``source``."""
    named = source / "dataset_02052023.csv"
    if named.is_file():
        return named
    found = sorted(source.glob("*.csv"))
    if len(found) != 1:
        raise InputError(f"{source} holds no dataset_02052023.csv and not exactly one *.csv.", param="source_dir")
    return found[0]


def read_rows(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(t_ns[n], values[n, 19] (NUMERIC order), cycle[n], label[n])`` of the rows with readings."""
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f, delimiter=";"))
    header = [h.strip() for h in rows[0]]
    need = ["Timestamp", "cycle", "Robot_ProtectiveStop", "grip_lost", *NUMERIC]
    missing = [c for c in need if c not in header]
    if missing:
        raise InputError(f"{path} has no column(s) {missing}; its columns are {header}.", param="source_dir")
    col = {c: header.index(c) for c in need}
    width = max(col.values()) + 1
    times, values, cycles, labels = [], [], [], []
    for r in rows[1:]:
        if len(r) < width or any(not r[col[c]].strip() for c in NUMERIC):
            continue
        try:
            values.append([float(r[col[c]].replace(",", ".")) for c in NUMERIC])
            stamp = datetime.fromisoformat(r[col["Timestamp"]].strip().replace("Z", "+00:00"))
        except ValueError as exc:
            raise InputError(f"{path}: row {r[0]!r} is unreadable ({exc}).", param="source_dir") from exc
        times.append(int(stamp.timestamp() * 1e6) * 1000)
        cycles.append(int(r[col["cycle"]]))
        stop, lost = r[col["Robot_ProtectiveStop"]].strip() == "True", r[col["grip_lost"]].strip() == "True"
        labels.append("protective_stop" if stop else "grip_lost" if lost else "normal")
    if not times:
        raise InputError(f"{path} has no row with every reading.", param="source_dir")
    return np.asarray(times, np.int64), np.asarray(values), np.asarray(cycles), np.asarray(labels, object)


def run_bounds(t_ns: np.ndarray, cycle: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop)]`` row ranges: a new run where the cycle counter changes or time jumps."""
    cut = np.flatnonzero((np.diff(cycle) != 0) | (np.diff(t_ns) > GAP_S * 1e9)) + 1
    edges = np.r_[0, cut, len(t_ns)]
    return list(zip(edges[:-1].tolist(), edges[1:].tolist()))


def streams(t_ns: np.ndarray, v: np.ndarray, labels: np.ndarray) -> list[Stream]:
    cur, spd, tmp, tool = v[:, 0:6], v[:, 6:12], v[:, 12:18], v[:, 18:19]
    return [
        Stream(
            "/joint_states",
            "sensor_msgs/msg/JointState",
            t_ns,
            lambda i: {"header": {"frame_id": "base"}, "name": JOINTS, "velocity": spd[i], "effort": cur[i]},
        ),
        Stream("/joint_temperatures", "std_msgs/msg/Float64MultiArray", t_ns, lambda i: {"data": tmp[i]}),
        Stream("/gripper/current", "std_msgs/msg/Float64MultiArray", t_ns, lambda i: {"data": tool[i]}),
        label_stream(t_ns, labels.tolist()),
    ]


ABOUT = (
    "Whole cycles in time order: the first 70% of runs train, the last 30% test; folds: 5 contiguous "
    "blocks of the training runs. No published split or figure was found for this data set."
)


def convert(source: Path, out: Path, force: bool) -> None:
    t_ns, values, cycle, labels = read_rows(find_csv(source))
    names = []
    for k, (a, b) in enumerate(run_bounds(t_ns, cycle)):
        target = output_file(out, f"run_{k:03d}_cycle_{cycle[a]:03d}.mcap", force)
        write_mcap(target, streams(t_ns[a:b], values[a:b], labels[a:b]))
        names.append(target.name)
    n_train = int(round(0.7 * len(names)))
    blocks = [names[i * n_train // 5 : (i + 1) * n_train // 5] for i in range(5)]
    write_splits(out, names[:n_train], names[n_train:], ABOUT, force, folds=blocks)


if __name__ == "__main__":
    sys.exit(main(__doc__ or "", convert))
