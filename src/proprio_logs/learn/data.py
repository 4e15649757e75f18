"""From fused frames to model inputs: windows, per-step targets, and frames from files.

Windows come from `proprio_logs.learn.windows.windows` (one definition of which rows form the
input at step t for every stage).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from proprio_logs.errors import ModelError
from proprio_logs.learn.windows import check_attributes
from proprio_logs.types import FusedFrame

if TYPE_CHECKING:
    from proprio_logs.ingest.recording import Progress


def windows(frame: FusedFrame, attributes: tuple[str, ...], window: int, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """float32[m, window, d] inputs and int64[m] row index of t, only where every row is valid."""
    check_attributes(frame, attributes)
    from proprio_logs.learn.windows import windows as cut_all

    return cut_all(frame, attributes, window, mode)  # type: ignore[arg-type]


def window_rows(
    frame: FusedFrame, attributes: tuple[str, ...], window: int, mode: str
) -> tuple[np.ndarray, np.ndarray, int]:
    """The windows of `windows`, uncut: rows float32[n, d], valid window starts, offset of t."""
    check_attributes(frame, attributes)
    from proprio_logs.learn.windows import window_rows as rows_of

    return rows_of(frame, attributes, window, mode)  # type: ignore[arg-type]


def labels(frame: FusedFrame, classes: Sequence[str]) -> np.ndarray:
    """int64[n] class index of ``commanded`` per row; -1 where absent or not a class."""
    lookup = {c: i for i, c in enumerate(classes)}
    cmd = frame.df["commanded"].to_list() if "commanded" in frame.df.columns else [None] * len(frame)
    return np.fromiter((lookup.get(c, -1) if c is not None else -1 for c in cmd), dtype=np.int64, count=len(cmd))


def near_transition(frame: FusedFrame) -> np.ndarray:
    """bool[n]: within the frame's trim of a change of ``commanded`` (False without the column)."""
    if "near_transition" not in frame.df.columns:
        return np.zeros(len(frame), dtype=bool)
    return frame.df["near_transition"].fill_null(False).to_numpy().astype(bool)


def attributes_of(profile, sensors: str | None) -> tuple[str, ...] | None:
    """The profile's attributes of the comma-separated sensor groups ``sensors`` (sensor names or
    IMU parts, `Profile.attribute_groups`), in the profile's order; None (all) without any."""
    if not sensors:
        return None
    groups = profile.attribute_groups()
    chosen: set[str] = set()
    for name in (s.strip() for s in sensors.split(",") if s.strip()):
        if name not in groups:
            raise ModelError(
                f"sensors: {name!r} is no sensor group of profile {profile.name!r}; expected some of {', '.join(groups)}.",
                param="sensors",
            )
        chosen.update(groups[name])
    return tuple(a for a in profile.attributes if a in chosen)


def other_annotations_of(frames: Sequence[FusedFrame], classes: Sequence[str]) -> dict[str, float]:
    """Seconds per annotation that is no class, summed over ``frames``, longest first: what
    training leaves out (`proprio_logs.fusion.labels.other_annotations`)."""
    from proprio_logs.fusion.labels import other_annotations

    total: dict[str, float] = {}
    for f in frames:
        if "commanded" in f.df.columns:
            for lab, sec in other_annotations(f.df["commanded"].to_list(), classes, 1.0 / f.rate_hz).items():
                total[lab] = total.get(lab, 0.0) + sec
    return dict(sorted(total.items(), key=lambda kv: -kv[1]))


def load_frames(
    paths: Sequence[Path],
    profile,
    *,
    trim_s: float | None = None,
    progress: Progress | None = None,
    workers: int = 1,
    on_frame: Callable[[Path], None] | None = None,
) -> list[FusedFrame]:
    """Fuse each recording (or read a fused ``.parquet``) with ``profile``; one frame per file.

    ``trim_s`` sets how far around a change of ``commanded`` a step is ``near_transition``;
    ``progress`` goes to `proprio_logs.ingest.open_recording` (one bar: pass one path per call).
    ``workers`` > 1 reads that many files at once in spawned processes (one compute thread
    each; ``progress`` is not used there), in input order; ``on_frame(path)`` after each file.
    """
    paths = [Path(p) for p in paths]
    if workers > 1 and len(paths) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        from proprio_logs._procs import one_thread_each

        out: dict[int, FusedFrame] = {}
        with (
            one_thread_each(),
            ProcessPoolExecutor(min(workers, len(paths)), mp_context=multiprocessing.get_context("spawn")) as pool,
        ):
            futures = [pool.submit(load_frames, [p], profile, trim_s=trim_s) for p in paths]
            for i, fut in enumerate(futures):
                out[i] = fut.result()[0]
                if on_frame:
                    on_frame(paths[i])
        return [out[i] for i in range(len(paths))]
    from proprio_logs.fusion import fuse, read_frame
    from proprio_logs.ingest import open_recording

    frames = []
    for p in paths:
        p = Path(p)
        if p.suffix == ".parquet":
            frame = read_frame(p)
            if frame.profile_name != profile.name:
                raise ModelError(
                    f"Fused frame {p} was made with profile {frame.profile_name!r}, not {profile.name!r}; "
                    "fuse the recording again with this profile or pass the recording itself."
                )
            if trim_s is not None:
                frame = _retrim(frame, trim_s)
        else:
            frame = fuse(open_recording(p, profile, progress=progress), profile, trim_s=trim_s)
        frames.append(frame)
        if on_frame:
            on_frame(p)
    return frames


def _retrim(frame: FusedFrame, trim_s: float) -> FusedFrame:
    """Recompute ``near_transition`` of a stored frame for another trim, from its label changes."""
    import dataclasses

    import polars as pl

    from proprio_logs.fusion.labels import near_transition as near_fn
    from proprio_logs.types import Annotations

    cmd = np.asarray(frame.df["commanded"].to_list(), dtype=object)
    keep = np.ones(len(cmd), dtype=bool)
    keep[1:] = cmd[1:] != cmd[:-1]
    keep &= cmd != None  # noqa: E711 (element-wise)
    ann = Annotations(frame.t_ns[keep].astype(np.int64), tuple(cmd[keep]))
    near = near_fn(ann, frame.t_ns, trim_s)
    return dataclasses.replace(frame, df=frame.df.with_columns(pl.Series("near_transition", near)))
