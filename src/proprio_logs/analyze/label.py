"""Label every grid step of a recording with the activity the body performed.

Batch path: ``open_recording -> fuse -> OnnxModel.predict``. Online path (``online=True``): the
recording's readings are replayed in time order through `proprio_logs.fusion.StreamingFuser`
and a causal model's `Stepper`, one reading at a time, as on the robot; it gives the same
predictions as the batch path with the same causal model and measures the per-step latency.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from proprio_logs.errors import ModelError
from proprio_logs.profiles import Profile, Sensor, load_profile
from proprio_logs.types import UNKNOWN, FusedFrame, Predictions, Recording, Stream

if TYPE_CHECKING:
    from proprio_logs.ingest.follow import Follow
    from proprio_logs.ingest.recording import Progress
    from proprio_logs.learn.inference import OnnxModel
    from proprio_logs.learn.ood import OODScore


@dataclass(frozen=True)
class LabelResult:
    """What `label_recording` produced.

    ``latency_ns`` (online only): int64[n] per emitted grid step, wall time from the reading
    that completed the step to its probabilities (fusion + model). ``batch_max_diff`` (online
    only): largest |probability difference| to the batch path with the same model.
    """

    recording: Recording
    frame: FusedFrame
    predictions: Predictions
    model_path: Path
    profile: Profile
    online: bool = False
    latency_ns: np.ndarray | None = None
    batch_max_diff: float | None = None
    batch_agrees: bool | None = None
    warnings: tuple[str, ...] = field(default=())
    extra_streams: dict[str, Stream] = field(default_factory=dict)
    """Streams of ``extra_sensors`` decoded in the same pass (not fused, not in ``recording``)."""
    ood: OODScore | None = None
    """How unlike the model's training data the recording is (None: the model has no training
    statistics); when ``ood.flagged``, its `OODScore.message` is among the ``warnings``."""

    def summary(self) -> LabelSummary:
        """Time per predicted activity and agreement with the command (`summarize`)."""
        return summarize(self.predictions, self.frame)

    def online_stats(self) -> dict[str, float | int | bool] | None:
        """The online path's per-step latency (µs: median, p99, max, over ``steps``) and its
        agreement with the batch path; None offline."""
        if not (self.online and self.latency_ns is not None and len(self.latency_ns)):
            return None
        lat = self.latency_ns / 1e3
        return {
            "steps": len(lat),
            "latency_median_us": float(np.median(lat)),
            "latency_p99_us": float(np.percentile(lat, 99)),
            "latency_max_us": float(lat.max()),
            "batch_agrees": bool(self.batch_agrees),
            "batch_max_diff": float(self.batch_max_diff or 0.0),
        }


def recording_profile(path: Path) -> Profile:
    """The shipped profile whose topics the recording holds; `ProfileError` if none does."""
    from proprio_logs.ingest import inspect
    from proprio_logs.ingest.recording import resolve_profile

    return resolve_profile(None, {t: info.type for t, info in inspect(path).topics.items()}, path)


def resolve_model(
    path: Path, *, model: Path | None = None, profile: Profile | str | None = None, online: bool = False
) -> tuple[Path, Profile]:
    """The model file and profile to label ``path`` with.

    A named model brings its profile (embedded in it); a given ``profile`` must be that one (see
    `load_model`). Without a model, the shipped model of the recording's profile: ``default``
    (centred) offline, ``causal`` online.
    """
    from proprio_logs.learn.defaults import default_model_path
    from proprio_logs.learn.inference import open_model

    prof = load_profile(profile) if isinstance(profile, (str, Path)) else profile
    if model is not None:
        own = open_model(model, prof).profile
        assert own is not None  # open_model raises otherwise
        return Path(model), own
    if prof is None:
        prof = recording_profile(Path(path))
    variant = "causal" if online else "default"
    found = default_model_path(prof.name, variant)
    if found is None:
        raise ModelError(
            f"No shipped {variant} model for profile {prof.name!r} (expected models/{prof.name}"
            f"{'-causal' if online else ''}.onnx); pass --model with a model trained by 'proprio-logs train'.",
            param="model",
        )
    return found, prof


def label_recording(
    path: Path,
    *,
    model: Path | None = None,
    online: bool = False,
    profile: Profile | str | None = None,
    time_source: str | None = None,
    extra_sensors: Callable[[Profile], Sequence[Sensor]] | None = None,
    progress: Progress | None = None,
    onnx: OnnxModel | None = None,
    follow: Follow | None = None,
) -> LabelResult:
    """Open, fuse and label one recording.

    ``time_source`` (``header``/``log``/``publish``) overrides the profile's clock choice.
    ``extra_sensors(profile)``: sensors to decode in the same pass over the file for later
    checks (e.g. wheel velocities); returned in ``extra_streams``. Where the recording cannot
    give them, they are left out and the recording is read for the profile's sensors alone.
    ``progress(done, total)``: messages decoded (see `proprio_logs.ingest.open_recording`).
    ``onnx``: the model, already loaded for ``profile`` (a `Profile`), so that a worker labelling
    many recordings loads it once (`proprio_logs.fleet`); ``model`` is then ignored.
    ``follow``: the recording is still being written; read it as it grows (see
    `proprio_logs.ingest.follow`) and label what arrived when following ends.

    Raises the stages' `ProprioLogsError` subclasses (unreadable recording, no matching
    profile, model for another profile, centred model with ``online``).
    """
    from proprio_logs.learn.inference import load_model

    path = Path(path)
    if onnx is not None and isinstance(profile, Profile):
        model_path, prof = Path(onnx.path or onnx.name), profile
    else:
        model_path, prof = resolve_model(path, model=model, profile=profile, online=online)
        onnx = load_model(model_path, prof)
    if online and not onnx.metadata.causal:
        onnx.stepper()  # raises the ModelError that says to use a causal model
    rec, extra = _open(path, prof, extra_sensors(prof) if extra_sensors else (), time_source, progress, follow)
    return label_opened(rec, prof, onnx, model_path, online=online, extra_streams=extra)


def label_opened(
    rec: Recording,
    prof: Profile,
    onnx: OnnxModel,
    model_path: Path,
    *,
    online: bool = False,
    extra_streams: dict[str, Stream] | None = None,
) -> LabelResult:
    """Fuse and label a recording already read with ``prof`` (``extra_streams``: streams the
    later checks need beyond the profile's, e.g. the wheels), with the loaded model ``onnx``."""
    from proprio_logs.fusion import fuse

    extra = extra_streams or {}
    if online and not onnx.metadata.causal:
        onnx.stepper()  # raises the ModelError that says to use a causal model
    warnings = list(rec.meta.warnings) + list(onnx.warnings)
    frame = fuse(rec, prof, rate_hz=onnx.metadata.rate_hz)
    batch = onnx.predict(frame)
    if not online:
        batch, ood = _score(onnx, frame, batch)
        return LabelResult(
            rec,
            frame,
            batch,
            model_path,
            prof,
            warnings=tuple(warnings + list(frame.warnings) + _ood_warning(ood)),
            extra_streams=extra,
            ood=ood,
        )
    sframe, pred, latency = _label_online(rec, prof, onnx, frame)
    diff, agrees = _compare(batch, pred)
    pred, ood = _score(onnx, sframe, pred)
    return LabelResult(
        rec,
        sframe,
        pred,
        model_path,
        prof,
        online=True,
        latency_ns=latency,
        batch_max_diff=diff,
        batch_agrees=agrees,
        warnings=tuple(warnings + list(sframe.warnings) + _ood_warning(ood)),
        extra_streams=extra,
        ood=ood,
    )


def _score(onnx: OnnxModel, frame: FusedFrame, pred: Predictions) -> tuple[Predictions, OODScore | None]:
    """``pred`` with its ``ood`` column (`OODScore.relative`: the larger of the attribute and
    penultimate-feature scores over their thresholds, above 1 out of distribution), and the
    recording's score (a model without training statistics: unchanged, None)."""
    ood = onnx.ood(frame)
    if ood is None or len(ood.per_step) != len(pred):
        return pred, None
    return replace(pred, ood=ood.relative), ood


def _ood_warning(ood: OODScore | None) -> list[str]:
    return [ood.message()] if ood is not None and ood.flagged else []


def _open(
    path: Path,
    prof: Profile,
    extra: Sequence[Sensor],
    time_source: str | None,
    progress: Progress | None = None,
    follow: Follow | None = None,
) -> tuple[Recording, dict[str, Stream]]:
    """One pass for the profile's sensors plus ``extra``; the recording holds the profile's only.
    A followed recording is read once, extras included (its wheels may simply not be there)."""
    from proprio_logs.errors import ProprioLogsError
    from proprio_logs.ingest import open_recording

    if follow is not None:
        both = open_recording(
            path,
            replace(prof, sensors=(*prof.sensors, *extra)),
            time_source=time_source,
            progress=progress,
            follow=True,
            idle_s=follow.idle_s,
        )
        both.meta.profile = prof
        own = {s.name for s in prof.sensors}
        extras = {k: v for k, v in both.streams.items() if k not in own and len(v)}
        return replace(both, streams={k: v for k, v in both.streams.items() if k in own}), extras
    if extra:
        try:
            both = open_recording(
                path, replace(prof, sensors=(*prof.sensors, *extra)), time_source=time_source, progress=progress
            )
        except ProprioLogsError:
            pass  # an extra the file lacks must not stop labelling: read the profile's alone
        else:
            both.meta.profile = prof  # read with the extras; the recording is the profile's
            own = {s.name for s in prof.sensors}
            streams = {k: v for k, v in both.streams.items() if k in own}
            extras = {k: v for k, v in both.streams.items() if k not in own}
            return replace(both, streams=streams), extras
    return open_recording(path, prof, time_source=time_source, progress=progress), {}


def _label_online(
    rec: Recording, prof: Profile, onnx, batch_frame: FusedFrame
) -> tuple[FusedFrame, Predictions, np.ndarray]:
    """Replay the recording reading by reading through StreamingFuser and the model's Stepper."""
    from proprio_logs.fusion import StreamingFuser
    from proprio_logs.fusion.frame import build_frame, nominal_periods

    names = [s.name for s in prof.sensors]
    fuser = StreamingFuser(
        prof,
        periods_ns=nominal_periods(rec, prof),
        rate_hz=onnx.metadata.rate_hz,
        fields={n: rec.streams[n].fields for n in names},
    )
    stepper = onnx.stepper()
    cols = np.array([prof.attributes.index(a) for a in onnx.metadata.attributes])
    t_all = np.concatenate([rec.streams[n].t_ns for n in names])
    who = np.concatenate([np.full(len(rec.streams[n]), k) for k, n in enumerate(names)])
    row_in = np.concatenate([np.arange(len(rec.streams[n])) for n in names])
    order = np.argsort(t_all, kind="stable")
    values = [rec.streams[n].values for n in names]
    t_rows: list[int] = []
    x_rows: list[np.ndarray] = []
    probs: list[np.ndarray | None] = []
    lat: list[int] = []
    clock = time.perf_counter_ns
    for j in order.tolist():
        k = int(who[j])
        start = clock()
        for r in fuser.push(names[k], int(t_all[j]), values[k][row_in[j]]):
            p = stepper.push(r.values[cols], r.valid)
            lat.append(clock() - start)
            t_rows.append(r.t_ns)
            x_rows.append(r.values)
            probs.append(p)
    n = len(t_rows)
    x = np.vstack(x_rows) if n else np.zeros((0, len(prof.attributes)))
    t = np.asarray(t_rows, dtype=np.int64)
    frame = build_frame(
        t,
        x,
        prof,
        recording=rec,
        rate_hz=onnx.metadata.rate_hz,
        trim_s=prof.trim_s,
        warnings=list(fuser.warnings),
    )
    classes = onnx.metadata.classes
    proba = np.full((n, len(classes)), np.nan, dtype=np.float32)
    valid = np.zeros(n, dtype=bool)
    for i, p in enumerate(probs):
        if p is not None:
            proba[i] = p
            valid[i] = True
    commanded = tuple(frame.df["commanded"].to_list())
    pred = Predictions(t_ns=t, classes=classes, proba=proba, valid=valid, commanded=commanded, model=onnx.name)
    return frame, pred, np.asarray(lat, dtype=np.int64)


def _compare(batch: Predictions, online: Predictions) -> tuple[float, bool]:
    """Largest |probability difference| on common steps, and whether labels and validity agree."""
    common, ib, io = np.intersect1d(batch.t_ns, online.t_ns, return_indices=True)
    if len(common) == 0:
        return float("nan"), False
    same_valid = bool((batch.valid[ib] == online.valid[io]).all())
    both = batch.valid[ib] & online.valid[io]
    diff = float(np.max(np.abs(batch.proba[ib][both] - online.proba[io][both]))) if both.any() else 0.0
    same_labels = bool((batch.predicted[ib] == online.predicted[io]).all())
    return diff, same_valid and same_labels and len(common) == len(batch) == len(online)


@dataclass(frozen=True)
class LabelSummary:
    """Seconds per predicted activity (``unknown`` for invalid steps) and agreement with the command."""

    seconds: dict[str, float]
    agreement: float | None
    """Fraction of valid steps annotated with a class where predicted == commanded (the steps and
    number `evaluate` scores as accuracy); None without such steps."""
    annotated_steps: int
    unknown_no_window_s: float = 0.0
    """Of the unknown time: steps whose fused row is valid but the model's window is not whole
    (recording edges, next to gaps). Counted only when ``summarize`` is given the frame."""
    unknown_missing_s: float = 0.0
    """Of the unknown time: steps whose fused row misses a sensor value."""
    other_annotations_s: dict[str, float] = field(default_factory=dict)
    """Seconds per annotation that is no class of the model: not annotated, so not scored."""


def summarize(pred: Predictions, frame: FusedFrame | None = None) -> LabelSummary:
    """Time per predicted activity and agreement with the commanded activity; with the fused
    ``frame`` of the same grid, why the unknown steps are unknown."""
    step_s = float(np.median(np.diff(pred.t_ns))) / 1e9 if len(pred) > 1 else 0.0
    predicted = pred.predicted
    labels, counts = np.unique(predicted.astype(str), return_counts=True)
    order = [c for c in (*pred.classes, UNKNOWN) if c in labels]
    seconds = {c: float(counts[list(labels).index(c)]) * step_s for c in order}
    agreement = None
    annotated = 0
    other: dict[str, float] = {}
    if pred.commanded is not None:
        from proprio_logs.fusion.labels import is_class, other_annotations

        cmd = np.asarray(pred.commanded, dtype=object)
        has = pred.valid & is_class(pred.commanded, pred.classes)
        annotated = int(has.sum())
        if annotated:
            agreement = float((predicted[has] == cmd[has]).mean())
        other = other_annotations(pred.commanded, pred.classes, step_s)
    no_window = missing = 0.0
    if frame is not None and len(frame) == len(pred) and np.array_equal(frame.t_ns, pred.t_ns):
        no_window = float((frame.valid & ~pred.valid).sum()) * step_s
        missing = float((~frame.valid).sum()) * step_s
    return LabelSummary(seconds, agreement, annotated, no_window, missing, other)
