"""HIRO snap assembly: a HIRO arm's wrist force/torque and joint angles at 200 Hz, by phase.

Source: https://github.com/HongminWu/HIRO_SA_DATA, commit 5773e0859eaa2a36db29377ec72d5ad539b645c4
(2017-04-21): ``REAL_HIRO_ONE_SA_SUCCESS/`` (45 successful trials, AIST Tsukuba, 2012-2014) and
``REAL_HIRO_ONE_SA_ERROR_CHARAC/`` (16 trials with induced errors, 2016; its README says 17). Licence: the error
folder is ODbL 1.0 (its license.txt, contents under DbCL 1.0); the success folder states none.
Lab: J. Rojas and colleagues (AIST, later Sun Yat-sen University); method papers: Rojas et al.,
"A relative-change-based hierarchical taxonomy for cantilever-snap assembly verification", IROS
2012, and "Towards snap sensing", IJMA 2013 (RCBHT: success/failure verification, not phases).

Files per trial folder: ``R_Torques.dat`` (``time Fx Fy Fz Mx My Mz``: wrench at the end
effector, N and N m, every 5 ms), ``R_Angles.dat`` (``time`` and six right-arm joint angles,
rad; the README says 7 DoF, the files hold 6), ``R_State.dat`` (the start times, s, of the
phases approach, rotation, insertion, mating; two times in most error trials, none in
ERROR-05, which is skipped). In the later success trials (S-22 on) the rotation phase lasts one
sample (5 ms): the protocol there runs approach, insertion, mating.

Written per trial ``<folder>.mcap``: ``/wrist/wrench`` (``geometry_msgs/WrenchStamped``,
frame ``r_wrist``), ``/joint_states`` (``sensor_msgs/JointState``, ``RARM_JOINT0..5``,
position only), ``/activity/commanded`` (the phase at each of R_State's times). Times: the
files' own, from `_common.T0_NS`.

Published method for phases: none found with a per-step figure (RCBHT classifies whole trials as
success or failure). Our split: whole trials, about 30 % of each protocol's trials (S-02..S-21,
S-22..S-46, errors) in test (seed 0); ``folds``: 5 trial-wise folds of the training trials.

    .venv/bin/python tools/datasets/hiro_snap.py /work/data/hiro_snap/raw/REAL_HIRO_ONE_SA_SUCCESS /work/data/hiro_snap/mcap
    .venv/bin/python tools/datasets/hiro_snap.py /work/data/hiro_snap/raw/REAL_HIRO_ONE_SA_ERROR_CHARAC /work/data/hiro_snap/mcap_error
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

from proprio_logs.errors import InputError

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (  # noqa: E402
    Stream,
    folds_by_run,
    label_stream,
    main,
    output_file,
    pick_test,
    read_table,
    seconds_to_ns,
    write_mcap,
    write_splits,
)

PHASES = ("approach", "rotation", "insertion", "mating")
JOINTS = [f"RARM_JOINT{k}" for k in range(6)]


def trials(source: Path) -> list[Path]:
    """Every folder under ``source`` (itself included) holding R_Torques.dat and R_State.dat."""
    found = sorted(p.parent for p in source.rglob("R_Torques.dat") if (p.parent / "R_State.dat").is_file())
    if not found:
        raise InputError(f"{source} has no trial folder with R_Torques.dat and R_State.dat.", param="source_dir")
    return found


def phase_times(path: Path) -> np.ndarray:
    """float64[k]: R_State's phase start times (one number per line; blank lines ignored)."""
    return np.asarray([float(x) for x in path.read_text(encoding="utf-8").split()], dtype=np.float64)


def protocol(name: str) -> str:
    """The trial's protocol group for a stratified split: early or late success trials, errors."""
    m = re.search(r"-S-(\d+)$", name)
    if m:
        return "success_early" if int(m.group(1)) <= 21 else "success_late"
    return "error"


def trial_streams(folder: Path, starts: np.ndarray) -> list[Stream]:
    ft = read_table(folder / "R_Torques.dat", 7)
    q = read_table(folder / "R_Angles.dat", 7)
    wrench = Stream(
        "/wrist/wrench",
        "geometry_msgs/msg/WrenchStamped",
        seconds_to_ns(ft[:, 0]),
        lambda i: {
            "header": {"frame_id": "r_wrist"},
            "wrench": {
                "force": {"x": ft[i, 1], "y": ft[i, 2], "z": ft[i, 3]},
                "torque": {"x": ft[i, 4], "y": ft[i, 5], "z": ft[i, 6]},
            },
        },
    )
    joints = Stream(
        "/joint_states",
        "sensor_msgs/msg/JointState",
        seconds_to_ns(q[:, 0]),
        lambda i: {"header": {"frame_id": "base"}, "name": JOINTS, "position": q[i, 1:7]},
    )
    return [wrench, joints, label_stream(seconds_to_ns(starts), list(PHASES[: len(starts)]))]


ABOUT = (
    "Whole trials: about 30% of each protocol's trials (success S-02..S-21, S-22..S-46, error trials) "
    "in test (seed 0); folds: 5 trial-wise folds of the training trials. No published per-step phase split or figure was found."
)


def convert(source: Path, out: Path, force: bool) -> None:
    groups: dict[str, list[str]] = {}
    skipped = []
    for folder in trials(source):
        starts = phase_times(folder / "R_State.dat")
        if len(starts) == 0 or len(starts) > len(PHASES):
            skipped.append(folder.name)
            continue
        target = output_file(out, f"{folder.name}.mcap", force)
        write_mcap(target, trial_streams(folder, starts))
        groups.setdefault(protocol(folder.name), []).append(target.name)
    if skipped:
        print(f"skipped (no usable phase times in R_State.dat): {', '.join(skipped)}", file=sys.stderr)
    test = pick_test(groups, 0.3, 0)
    train = sorted(n for g in groups.values() for n in g if n not in test)
    folds = folds_by_run({g: [n for n in runs if n not in test] for g, runs in groups.items()}, 5, 0)
    write_splits(out, train, test, ABOUT, force, folds=folds, skipped=sorted(skipped))


if __name__ == "__main__":
    sys.exit(main(__doc__ or "", convert))
