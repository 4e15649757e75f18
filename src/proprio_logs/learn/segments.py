"""Segment classifiers: which motion is it, after the first n readings? (the method's experiment 1)

A *segment* is a run of one annotation (``commanded``) in a fused frame, other than the
profile's standing class; its readings from its first grid step up to the first invalid one
form one sequence float[len, d]. A segment model maps the first ``n`` readings, ``x:
float32[B, n, d]`` (raw fused values, 1 <= n <= ``window``), to ``proba: float32[B, C]``, and is
one ONNX file with `ModelMetadata` (``window`` = the longest prefix, ``training["segment"]``
True) like the per-step models. The kinds (`kinds.SEGMENT_KINDS`: the method's ``hausdorff-nn``,
``lstm-mixed``, ``lstm-per-n``; this project's ``gru-prefix``, ``lda-prefix``) are fitted in
`segment_models`; torch trains and exports them, onnxruntime predicts. What each kind does and
why: docs/calibration.md ("learn/segments.py").
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from proprio_logs._io import atomic_path
from proprio_logs.errors import ModelError
from proprio_logs.learn.artifact import to_onnx_bytes
from proprio_logs.learn.inference import _metadata, _session, check_model_file, model_profile
from proprio_logs.learn.kinds import SEGMENT_KINDS, FitRequest, Fitted, SegmentData, TrainData, resolve
from proprio_logs.learn.metadata import ModelMetadata
from proprio_logs.learn.windows import check_attributes
from proprio_logs.profiles import Profile
from proprio_logs.types import FusedFrame

if TYPE_CHECKING:
    import onnxruntime as ort

DEFAULT_LENGTH = 70  # readings: the method's 7 s at 10 Hz
DEFAULT_LENGTHS = (1, 2, 3, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70)
HAUSDORFF_TAU = 0.05
LDA_SHRINKAGES = (1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.03, 0.1, 0.3, 0.9)
"""``lda-prefix``'s choices, one per n by cross-validation on the training recordings
(`segment_models.choose_shrinkage`). Smaller ones gained no more than noise in that of experiment
1's training recordings, and the (float32) weights grow as 1 / shrinkage."""
LDA_WINDOW = 5
"""Readings either side of n whose cross-validated accuracies are averaged to choose n's shrinkage:
one n's held-out predictions alone would choose by their noise (neighbouring n share most readings)."""
LDA_FOLDS = 7
"""Folds of that cross-validation, by recording (leave-one-recording-out for up to 7 recordings)."""


def is_segment_kind(kind: str) -> bool:
    return kind in SEGMENT_KINDS


@dataclass(frozen=True)
class SegmentRun:
    """One annotated segment of a frame: grid steps ``[start, end)`` annotated ``label``, of which
    ``[start, stop)`` are its readings (up to the first invalid step, at most ``max_len``)."""

    label: str
    start: int
    stop: int
    end: int


def segment_runs(
    frame: FusedFrame,
    attributes: tuple[str, ...],
    *,
    max_len: int = DEFAULT_LENGTH,
    exclude: Sequence[str | None] = ("standing", None),
    min_len: int = 1,
) -> tuple[list[SegmentRun], np.ndarray]:
    """The frame's segments (runs of ``commanded`` not in ``exclude``, with at least ``min_len``
    readings) and its readings float32[n, d] of ``attributes``."""
    check_attributes(frame, attributes, reader="the segment model")
    x = frame.matrix(attributes).astype(np.float32)
    if "commanded" not in frame.df.columns:
        return [], x
    ok = frame.valid.astype(bool) & ~np.isnan(x).any(axis=1)
    cmd = np.asarray(frame.df["commanded"].to_list(), dtype=object)
    change = np.flatnonzero(np.r_[True, cmd[1:] != cmd[:-1]])
    ends = np.r_[change[1:], len(cmd)]
    runs = []
    for s, e in zip(change, ends):
        if cmd[s] in exclude:
            continue
        bad = np.flatnonzero(~ok[s:e])
        stop = min(s + (int(bad[0]) if len(bad) else e - s), s + max_len)
        if stop - s >= min_len:
            runs.append(SegmentRun(str(cmd[s]), int(s), int(stop), int(e)))
    return runs, x


def segment_sequences(
    frames: Sequence[FusedFrame],
    attributes: tuple[str, ...],
    *,
    max_len: int = DEFAULT_LENGTH,
    exclude: Sequence[str | None] = ("standing", None),
    min_len: int = 1,
) -> tuple[list[np.ndarray], list[str]]:
    """Segments of every frame (`segment_runs`) as float32[len_i, d] sequences and their labels."""
    seqs: list[np.ndarray] = []
    labs: list[str] = []
    for f in frames:
        runs, x = segment_runs(f, attributes, max_len=max_len, exclude=exclude, min_len=min_len)
        seqs += [x[r.start : r.stop] for r in runs]
        labs += [r.label for r in runs]
    return seqs, labs


def steps_since_change(frame: FusedFrame) -> np.ndarray:
    """int64[n]: 1 on the first step of each run of ``commanded``, 2 on the next, ...; 0 without a label."""
    if "commanded" not in frame.df.columns:
        return np.zeros(len(frame), np.int64)
    cmd = np.asarray(frame.df["commanded"].to_list(), dtype=object)
    out = np.zeros(len(cmd), np.int64)
    k = 0
    for i in range(len(cmd)):
        k = k + 1 if i and cmd[i] == cmd[i - 1] else 1
        out[i] = k if cmd[i] is not None else 0
    return out


@dataclass
class SegmentTrainResult:
    """A trained segment model (`torch.nn.Module`, raw prefixes in, probabilities out) and its metadata."""

    model: Any
    metadata: Any
    seconds: float = 0.0
    n_train: int = 0
    history: list[float] = field(default_factory=list)


def default_attributes(profile: Profile) -> tuple[str, ...]:
    """The joint angles (the method's input), else every attribute of the profile."""
    groups = profile.attribute_groups()
    return tuple(groups["joint"]) if "joint" in groups else tuple(profile.attributes)


def train_segments(
    frames: Sequence[FusedFrame],
    profile: Profile,
    *,
    kind: str,
    attributes: tuple[str, ...] | None = None,
    max_len: int = DEFAULT_LENGTH,
    lengths: Sequence[int] | None = None,
    epochs: int | None = None,
    seed: int = 0,
    batch_size: int = 100,
    on_epoch: Callable[[str], None] | None = None,
) -> SegmentTrainResult:
    """Train a segment model of ``kind`` on the segments of ``frames`` (full ``max_len`` ones only).

    ``lengths``: the prefix lengths of ``lstm-per-n`` (default `DEFAULT_LENGTHS` up to ``max_len``).
    ``epochs``: per network (default the kind's, `kinds.SegmentKind.epochs`). Reproducible for a
    seed on one machine.
    """
    import torch

    if kind not in SEGMENT_KINDS:
        raise ModelError(
            f"kind {kind!r} is no segment model kind; expected one of {', '.join(SEGMENT_KINDS)}.", param="kind"
        )
    if max_len < 1:
        raise ModelError(f"max_len must be at least 1 reading, got {max_len}.", param="max_len")
    attributes = tuple(attributes or default_attributes(profile))
    standing = getattr(profile, "standing_class", "standing") or None
    seqs: list[np.ndarray] = []
    labs: list[str] = []
    groups: list[int] = []  # recording of each segment: lda-prefix's cross-validation folds
    for i, f in enumerate(frames):
        s, lab = segment_sequences([f], attributes, max_len=max_len, exclude=(standing, None), min_len=max_len)
        seqs, labs, groups = seqs + s, labs + lab, groups + [i] * len(s)
    if not seqs:
        raise ModelError(
            f"No training segments of {max_len} valid readings: the recordings have no annotated segment (other than "
            f"{standing!r}) that long; record longer segments (simulate --scenario arm-motions) or lower the length."
        )
    classes = tuple(sorted(set(labs)))
    if len(classes) < 2:
        raise ModelError(f"Segment models need at least two classes; the training segments are all {classes[0]!r}.")
    x = np.stack(seqs).astype(np.float32)
    y = np.array([classes.index(c) for c in labs], np.int64)
    lengths = tuple(sorted({int(n) for n in (lengths or DEFAULT_LENGTHS) if 1 <= int(n) <= max_len} | {max_len}))
    spec = SEGMENT_KINDS[kind]
    epochs = spec.epochs if epochs is None else int(epochs)
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    t0 = time.perf_counter()
    history: list[float] = []
    data = SegmentData(x, y, len(classes), np.array(groups), lengths, epochs, seed, batch_size, history, on_epoch)
    model, extra = resolve(spec.train)(data)
    model.eval()
    seconds = time.perf_counter() - t0
    meta = ModelMetadata.trained(
        kind,
        profile,
        frames[0].rate_hz,
        attributes=attributes,
        classes=classes,
        window=max_len,
        causal=True,
        training={
            "segment": True,
            "recordings": [Path(f.source).name if f.source else "" for f in frames],
            "seed": seed,
            "epochs": epochs,
            "n_segments": int(len(x)),
            "lengths": None,
            "seconds": round(seconds, 2),
            "torch": torch.__version__,
            **extra,
        },
    )
    return SegmentTrainResult(model, meta, seconds, int(len(x)), history)


def fit_segments(request: FitRequest, data: TrainData) -> Fitted:
    """Every segment kind's ``fit`` hook (`kinds.SegmentKind.fit`): `train_segments` on the
    recordings fused, saved with `save_segment_model`."""
    frames = data.frames(request.recordings, "fusing")
    res = train_segments(
        frames,
        request.profile,
        kind=request.kind,
        attributes=request.attributes,
        epochs=request.epochs,
        seed=request.seed,
    )
    n = len(res.metadata.classes)
    return Fitted(
        lambda path: save_segment_model(res, path),
        f"{request.kind} segment model, {n} class{'' if n == 1 else 'es'}, "
        f"{res.n_train:,} segment{'' if res.n_train == 1 else 's'}, {res.seconds:.1f} s",
    )


def save_segment_model(res: SegmentTrainResult, path: Path | str) -> Path:
    """Write the segment model as one ``.onnx`` file (atomically), inputs ``x: float32[B, n, d]``."""
    blob = to_onnx_bytes(res.model, res.metadata, input_axes={0: "batch", 1: "readings"}, what="segment model")
    with atomic_path(Path(path)) as tmp:
        tmp.write_bytes(blob)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
    return Path(path)


class SegmentModel:
    """A segment model file opened with onnxruntime: `predict_prefix(sequences, n)`."""

    def __init__(
        self,
        session: ort.InferenceSession,
        metadata: ModelMetadata,
        path: Path | None = None,
        profile: Profile | None = None,
    ) -> None:
        self._session = session
        self.metadata = metadata
        self.path = path
        self.profile = profile
        self._input = session.get_inputs()[0].name

    @property
    def name(self) -> str:
        return self.path.name if self.path else self.metadata.kind

    def predict_prefix(self, sequences: Sequence[np.ndarray], n: int) -> np.ndarray:
        """float32[B, C] probabilities from the first ``n`` readings of each sequence (each >= n long)."""
        m = self.metadata
        if not 1 <= n <= m.window:
            raise ModelError(f"Model {self.name} classifies 1 to {m.window} readings, got n = {n}.", param="n")
        if not len(sequences):
            return np.zeros((0, len(m.classes)), np.float32)
        short = [len(s) for s in sequences if len(s) < n]
        if short:
            raise ModelError(f"predict_prefix(n={n}) got {len(short)} sequences shorter than {n} readings.")
        x = np.ascontiguousarray(np.stack([np.asarray(s[:n], np.float32) for s in sequences]))
        if x.shape[2] != len(m.attributes):
            raise ModelError(f"Model {self.name} takes {len(m.attributes)} attributes per reading, got {x.shape[2]}.")
        batch = max(1, 4096 // n)
        return np.concatenate(
            [self._session.run(None, {self._input: x[i : i + batch]})[0] for i in range(0, len(x), batch)]
        )


def is_segment_metadata(meta: ModelMetadata) -> bool:
    return bool(meta.training.get("segment")) and meta.kind in SEGMENT_KINDS


def open_segment_model(path: Path | str) -> SegmentModel:
    """Open a segment model file (`ModelError` if it is a per-step model or no proprio-logs model)."""
    path = Path(path)
    check_model_file(path, "train one with 'proprio-logs train --kind hausdorff-nn' or another segment kind")
    session = _session(str(path), str(path))
    meta = _metadata(session, str(path))
    if not is_segment_metadata(meta):
        raise ModelError(f"Model {path.name} is a per-step {meta.kind} model, not a segment model.")
    return SegmentModel(session, meta, path, model_profile(meta, path.name))
