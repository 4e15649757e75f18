"""BorealTC: a Husky A200's terrain runs (IMU, wheel currents and speeds), one terrain per run.

Source: https://github.com/norlab-ulaval/BorealTC, commit fe64e386694528899db299e78a859dcab82f6b01
(2025-01-01), folder ``data/borealtc/``. Licence: data CC0 1.0 (data/borealtc/README.md; code MIT).
Lab: Norlab, Université Laval (Québec). Paper: D. LaRocque, W. Guimont-Martin, D.-A. Duclos,
P. Giguère, F. Pomerleau, "Proprioception Is All You Need: Terrain Classification for Boreal
Forests", IROS 2024 (arXiv:2403.16877).

Files: ``<TERRAIN>/imu_XX.csv`` (``time,wx,wy,wz,ax,ay,az``: s from the run's start, rad/s,
m/s^2, 100 Hz, no orientation) and ``<TERRAIN>/pro_XX.csv`` (``time,curL,curR,velL,velR``: left
and right motor currents in A and wheel speeds as given, ~6.5 Hz); terrains ASPHALT, FLOORING,
ICE, SANDY_LOAM, SNOW; ``MIXED/pro_00.csv`` adds a ``terrain`` column (per-row label, blank where
unlabelled). The stored snapshot lacks files of 4 MiB and more: FLOORING/imu_04, imu_06,
ICE/imu_01 and MIXED/imu_00, so those runs are skipped (MIXED is written wheels-only, see below).

Written per run ``<terrain>_XX.mcap``: ``/imu/data`` (``sensor_msgs/Imu``, orientation absent:
covariance[0] = -1), ``/wheels/joint_states`` (``sensor_msgs/JointState``, ``left_wheel``,
``right_wheel``: velocity = velL/velR, effort = curL/curR, no position), ``/activity/commanded``
(the terrain, lower case, once at the run's first reading). Times: the files' own, from
`_common.T0_NS`. ``mixed_00.mcap`` (wheels only, the per-row terrain, ``unlabelled`` where blank)
is listed under ``extra`` in splits.json, in neither train nor test.

Published method: Vulpi et al.'s CNN on multi-channel spectrograms of 1.7 s windows (Hamming
window), reproduced in this repo: accuracy 93.96 %, macro-F1 93.99 % (mean of the per-class F of
``metrics/husky/CNN-1700-hamming.dat``); their Mamba 93.68 % (``mamba-1700-optim2.dat``). Their
split: every run cut into 5 s partitions, a stratified 5-fold over the partitions (seed 21), so
partitions of one run are in train and test: a split by time inside runs. Ours: whole runs, about
30 % of each terrain's runs held out (seed 0), plus ``folds``: 5 run-wise folds of the training runs for a
cross-validation comparable in size to theirs.

    .venv/bin/python tools/datasets/borealtc.py /work/data/borealtc/raw /work/data/borealtc/mcap
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from proprio_logs.errors import InputError

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (  # noqa: E402
    UNLABELLED,
    Stream,
    folds_by_run,
    imu_message,
    label_stream,
    main,
    output_file,
    pick_test,
    read_columns,
    seconds_to_ns,
    write_mcap,
    write_splits,
)

IMU_COLUMNS = ("time", "wx", "wy", "wz", "ax", "ay", "az")
WHEELS = ["left_wheel", "right_wheel"]


def wheel_stream(pro: np.ndarray) -> Stream:
    """``/wheels/joint_states`` from ``time, curL, curR, velL, velR`` rows."""
    t_ns = seconds_to_ns(pro[:, 0])
    return Stream(
        "/wheels/joint_states",
        "sensor_msgs/msg/JointState",
        t_ns,
        lambda i: {
            "header": {"frame_id": "base_link"},
            "name": WHEELS,
            "velocity": pro[i, 3:5],
            "effort": pro[i, 1:3],
        },
    )


def imu_stream(imu: np.ndarray) -> Stream:
    """``/imu/data`` from ``time, wx, wy, wz, ax, ay, az`` rows."""
    return Stream(
        "/imu/data",
        "sensor_msgs/msg/Imu",
        seconds_to_ns(imu[:, 0]),
        lambda i: imu_message(imu[i, 1:4], imu[i, 4:7], "imu_link"),
    )


def runs(source: Path) -> tuple[dict[str, tuple[Path, Path]], list[str]]:
    """``{run name: (imu csv, pro csv)}`` for every terrain folder's complete runs, and the
    names of runs that lack one of the two files."""
    found: dict[str, tuple[Path, Path]] = {}
    skipped: list[str] = []
    for folder in sorted(p for p in source.iterdir() if p.is_dir() and p.name != "MIXED"):
        ids = {f.stem.split("_", 1)[1] for f in folder.glob("*_*.csv") if f.stem.split("_", 1)[0] in ("imu", "pro")}
        for run_id in sorted(ids, key=lambda s: (len(s), s)):
            imu, pro = folder / f"imu_{run_id}.csv", folder / f"pro_{run_id}.csv"
            name = f"{folder.name.lower()}_{run_id}"
            if imu.is_file() and pro.is_file():
                found[name] = (imu, pro)
            else:
                skipped.append(name)
    if not found:
        raise InputError(
            f"{source} has no terrain folder with imu_XX.csv and pro_XX.csv pairs (the layout of "
            f"BorealTC's data/borealtc/ and data/vulpi/).",
            param="source_dir",
        )
    return found, skipped


def convert_terrain_runs(
    source: Path, out: Path, force: bool, *, pro_columns: tuple[str, ...], about: str, seed: int = 0
) -> None:
    """Every complete run of ``source`` to ``out/<terrain>_XX.mcap`` and the run-wise splits."""
    found, skipped = runs(source)
    targets = {name: output_file(out, f"{name}.mcap", force) for name in found}
    groups: dict[str, list[str]] = {}
    for name, (imu_csv, pro_csv) in found.items():
        imu = read_columns(imu_csv, IMU_COLUMNS)
        pro = read_columns(pro_csv, pro_columns)
        terrain = name.rsplit("_", 1)[0]
        t_first = min(imu[0, 0], pro[0, 0])
        labels = label_stream(seconds_to_ns(np.array([t_first])), [terrain])
        write_mcap(targets[name], [imu_stream(imu), wheel_stream(pro), labels])
        groups.setdefault(terrain, []).append(targets[name].name)
    if skipped:
        print(f"skipped (a file missing from the source): {', '.join(skipped)}", file=sys.stderr)
    extra: list[str] = []
    mixed = source / "MIXED" / "pro_00.csv"
    if mixed.is_file():
        extra.append(convert_mixed(mixed, output_file(out, "mixed_00.mcap", force), pro_columns))
    test = pick_test(groups, 0.3, seed)
    train = sorted(n for g in groups.values() for n in g if n not in test)
    folds = folds_by_run({g: [n for n in runs if n not in test] for g, runs in groups.items()}, 5, seed)
    write_splits(out, train, test, about, force, folds=folds, extra=extra, skipped=sorted(skipped))


def convert_mixed(path: Path, target: Path, pro_columns: tuple[str, ...]) -> str:
    """The MIXED run (wheels only; its IMU file is absent) with its per-row terrain labels."""
    pro = read_columns(path, pro_columns)
    lines = path.read_text(encoding="utf-8").splitlines()
    col = lines[0].split(",").index("terrain")
    rows = [line.split(",") for line in lines[1:] if line.strip()]
    terrain = [(r[col].strip().lower() or UNLABELLED) for r in rows if len(r) > col]
    if len(terrain) != len(pro):
        raise InputError(f"{path}: {len(pro)} readings but {len(terrain)} terrain labels.", param="source_dir")
    write_mcap(target, [wheel_stream(pro), label_stream(seconds_to_ns(pro[:, 0]), terrain)])
    return target.name


ABOUT = (
    "Whole runs: about 30% of each terrain's runs in test (seed 0); folds: 5 run-wise folds of the training runs. The "
    "published split (LaRocque et al. 2024) is a stratified 5-fold over 5 s partitions of every run "
    "(seed 21): partitions of one run in train and test."
)


def convert(source: Path, out: Path, force: bool) -> None:
    convert_terrain_runs(source, out, force, pro_columns=("time", "curL", "curR", "velL", "velR"), about=ABOUT)


if __name__ == "__main__":
    sys.exit(main(__doc__ or "", convert))
