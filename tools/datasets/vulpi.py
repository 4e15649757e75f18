"""Vulpi et al.'s Husky terrain runs (IMU, wheel speeds and currents), one terrain per run.

Source: https://github.com/norlab-ulaval/BorealTC, commit fe64e386694528899db299e78a859dcab82f6b01,
folder ``data/vulpi/``: BorealTC's CSV copy of the ``.mat`` files of
https://github.com/Ph0bi0/T_DEEP (commit 5c935841360f306b5352dcccd00d518ba5148912, 2021-01-11).
Licence: none stated by T_DEEP; redistributed in the BorealTC repository (MIT). Lab:
Politecnico di Bari with CNR-STIIMA. Paper: F. Vulpi, A. Milella, R. Marani, G. Reina,
"Recurrent and convolutional neural networks for deep terrain classification by autonomous
robots", Journal of Terramechanics 96 (2021), doi:10.1016/j.jterra.2020.12.002.

Files: ``<TERRAIN>/imu_N.csv`` (``time,wx,wy,wz,ax,ay,az``: s, rad/s, m/s^2, 50 Hz, no
orientation) and ``<TERRAIN>/pro_N.csv`` (``time,velL,velR,curL,curR``: wheel speeds as given,
motor currents in A, 15 Hz); terrains CONCRETE (6 runs), DIRT_ROAD (1), PLOUGHED (6),
UNPLOUGHED (5). Written as `borealtc` writes its runs (same topics and fields).

Published method: the CNN on spectrograms of 1.7 s windows (T_DEEP's MAIN.m), as reproduced by
BorealTC on this copy: accuracy 94.12 %, macro-F1 94.17 % (mean per-class F of
``metrics/vulpi/CNN-1700-hamming.dat``); split: stratified 5-fold over 5 s partitions of every
run (seed 21), partitions of one run in train and test. Ours: whole runs, about 30 % of each
terrain's runs in test (seed 0); DIRT_ROAD has a single run, so it is in training only and no
test run shows dirt road; ``folds``: 5 run-wise folds of the training runs.

    .venv/bin/python tools/datasets/vulpi.py /work/data/vulpi/raw /work/data/vulpi/mcap
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import main  # noqa: E402
from borealtc import convert_terrain_runs  # noqa: E402

ABOUT = (
    "Whole runs: about 30% of each terrain's runs in test (seed 0); a terrain with one run "
    "(dirt_road) is in training only; folds: 5 run-wise folds of the training runs. The published split (BorealTC's "
    "reproduction of Vulpi et al. 2021) is a stratified 5-fold over 5 s partitions of every run."
)


def convert(source: Path, out: Path, force: bool) -> None:
    convert_terrain_runs(source, out, force, pro_columns=("time", "curL", "curR", "velL", "velR"), about=ABOUT)


if __name__ == "__main__":
    sys.exit(main(__doc__ or "", convert))
