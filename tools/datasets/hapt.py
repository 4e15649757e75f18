"""HAPT: people's waist smartphone IMU at 50 Hz, 6 activities and 6 postural transitions.

Source: UCI data set 341, "Smartphone-Based Recognition of Human Activities and Postural
Transitions" (doi:10.24432/C54G7M), its ``RawData/`` copied into
https://github.com/TWWinde/Human_Activity_Recognition, commit
c4dd63214b729a418cfaf10b2a011ed82d33e668, folder ``human_activity_recognition/data/RawData/``
(61 experiments of 30 volunteers, 2 each, one 3). Licence: CC BY 4.0 (UCI). Lab: Smartlab,
Università degli Studi di Genova, with UPC BarcelonaTech. Paper: J.-L. Reyes-Ortiz, L. Oneto,
A. Samà, X. Parra, D. Anguita, "Transition-Aware Human Activity Recognition Using
Smartphones", Neurocomputing 171 (2016).

Files: ``acc_expXX_userYY.txt`` (3 columns, acceleration in g) and ``gyro_expXX_userYY.txt``
(3 columns, rad/s), one row per 1/50 s, no timestamps; ``labels.txt``: ``experiment user activity
first last`` (sample numbers from 1, inclusive); activities 1-12: walking, walking_upstairs,
walking_downstairs, sitting, standing, laying, stand_to_sit, sit_to_stand, sit_to_lie,
lie_to_sit, stand_to_lie, lie_to_stand. Samples outside every labelled span are ``unlabelled``.

Written per experiment ``expXX_userYY.mcap``: ``/imu/data`` (``sensor_msgs/Imu``, acceleration
in m/s^2 (g x 9.80665), orientation absent: covariance[0] = -1), times uniform at the
documented 50 Hz from `_common.T0_NS`; ``/activity/commanded`` at each label change.

Published method: TAHAR (an SVM on 561 features of 2.56 s windows, with probability filtering
of consecutive windows; Reyes-Ortiz et al. 2016), on the data set's own split by person: 21
volunteers train, 9 test (2, 4, 9, 10, 12, 13, 18, 20, 24). Ours is that split, by person;
``folds``: 5 person-wise folds of the training volunteers.

    .venv/bin/python tools/datasets/hapt.py /work/data/hapt/raw/RawData /work/data/hapt/mcap
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

from proprio_logs.errors import InputError

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (  # noqa: E402
    T0_NS,
    UNLABELLED,
    Stream,
    folds_by_run,
    imu_message,
    label_stream,
    main,
    output_file,
    read_table,
    write_mcap,
    write_splits,
)

RATE_HZ = 50.0
G = 9.80665
ACTIVITIES = (
    "walking",
    "walking_upstairs",
    "walking_downstairs",
    "sitting",
    "standing",
    "laying",
    "stand_to_sit",
    "sit_to_stand",
    "sit_to_lie",
    "lie_to_sit",
    "stand_to_lie",
    "lie_to_stand",
)
TEST_USERS = (2, 4, 9, 10, 12, 13, 18, 20, 24)
NAME = re.compile(r"acc_exp(\d+)_user(\d+)\.txt$")


def experiments(source: Path) -> list[tuple[int, int]]:
    """``[(experiment, user)]`` of every ``acc_expXX_userYY.txt`` that has its gyro file."""
    found = []
    for p in sorted(source.glob("acc_exp*_user*.txt")):
        m = NAME.search(p.name)
        if m and (source / p.name.replace("acc_", "gyro_", 1)).is_file():
            found.append((int(m.group(1)), int(m.group(2))))
    if not found:
        raise InputError(
            f"{source} has no acc_expXX_userYY.txt with its gyro file (HAPT's RawData).", param="source_dir"
        )
    return found


def labels_per_sample(spans: np.ndarray, n: int) -> list[str]:
    """The label of each of ``n`` samples from ``[activity, first, last]`` rows (1-based)."""
    out = np.full(n, UNLABELLED, dtype=object)
    for act, first, last in spans.astype(int):
        if not 1 <= act <= len(ACTIVITIES):
            raise InputError(f"labels.txt: activity {act} is none of 1..{len(ACTIVITIES)}.", param="source_dir")
        out[max(first - 1, 0) : min(last, n)] = ACTIVITIES[act - 1]
    return out.tolist()


def experiment_streams(source: Path, stem: str, spans: np.ndarray) -> list[Stream]:
    """The IMU and label streams of one experiment (``spans``: its labels.txt rows' last 3 columns)."""
    acc = read_table(source / f"acc_{stem}.txt", 3) * G
    gyro = read_table(source / f"gyro_{stem}.txt", 3)
    n = min(len(acc), len(gyro))
    t_ns = T0_NS + np.round(np.arange(n) * (1e9 / RATE_HZ)).astype(np.int64)
    imu = Stream("/imu/data", "sensor_msgs/msg/Imu", t_ns, lambda i: imu_message(gyro[i], acc[i], "phone"))
    return [imu, label_stream(t_ns, labels_per_sample(spans, n))]


def convert(source: Path, out: Path, force: bool) -> None:
    table = read_table(source / "labels.txt", 5)
    groups: dict[str, list[str]] = {}
    train, test = [], []
    for exp, user in experiments(source):
        stem = f"exp{exp:02d}_user{user:02d}"
        target = output_file(out, f"{stem}.mcap", force)
        spans = table[(table[:, 0] == exp) & (table[:, 1] == user)][:, 2:5]
        write_mcap(target, experiment_streams(source, stem, spans))
        (test if user in TEST_USERS else train).append(target.name)
        if user not in TEST_USERS:
            groups.setdefault(f"user{user:02d}", []).append(target.name)
    # person-wise folds: deal whole volunteers (both of a volunteer's experiments together)
    people = folds_by_run({"all": sorted(groups)}, 5, 0)
    folds = [sorted(run for person in fold for run in groups[person]) for fold in people]
    about = (
        "The data set's own split by person: volunteers 2, 4, 9, 10, 12, 13, 18, 20, 24 test, the other "
        "21 train; folds: 5 person-wise folds of the training volunteers."
    )
    write_splits(out, train, test, about, force, folds=folds)


if __name__ == "__main__":
    sys.exit(main(__doc__ or "", convert))
