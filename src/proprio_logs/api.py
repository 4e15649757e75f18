"""The front door in Python: the pipeline as a few calls on in-memory objects.

    import proprio_logs as pl
    rec = pl.open_recording("run.mcap")          # profile matched, in rec.meta.profile
    res = pl.label(rec)                          # the profile's shipped model (or model=...)
    devs = pl.diff_control(rec, res)             # physical check included, no second read
    pl.save_rrd("run.rrd", rec, res, devs)
    frame = pl.fuse(rec)

Only `open_recording` takes a path (and `load_view`, the whole of ``proprio-logs view``'s
reading from a file); every other call takes what the one before gave. The stages underneath
(``ingest``, ``fusion``, ``learn``, ``analyze``, ``export``) are the same the CLI runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from proprio_logs.errors import ProfileError

if TYPE_CHECKING:
    from proprio_logs.analyze.control import DiffResult
    from proprio_logs.analyze.deviations import Deviation
    from proprio_logs.analyze.label import LabelResult
    from proprio_logs.ingest.recording import Progress
    from proprio_logs.learn.evaluate import Evaluation
    from proprio_logs.learn.train import TrainResult
    from proprio_logs.profiles import Profile
    from proprio_logs.types import FusedFrame, Predictions, Recording


def open_recording(
    path: Path | str,
    profile: Profile | str | None = None,
    *,
    time_source: str | None = None,
    progress: Progress | None = None,
) -> Recording:
    """Read a recording for ``profile`` (None: the shipped profile its topics match), plus, in
    the same pass, the streams the analyses need beyond the profile's sensors (a wheeled base's
    wheel joints, for `diff_control`'s physical check) where the file has them."""
    from proprio_logs.analyze.label import _open, recording_profile
    from proprio_logs.analyze.physical import wheel_sensors
    from proprio_logs.profiles import load_profile

    path = Path(path)
    prof = load_profile(profile) if isinstance(profile, (str, Path)) else profile or recording_profile(path)
    rec, extra = _open(path, prof, wheel_sensors(prof), time_source, progress)
    return replace(rec, streams={**rec.streams, **extra}) if extra else rec


def _profile(recording: Recording) -> Profile:
    prof = recording.meta.profile
    if prof is None:
        raise ProfileError(
            f"Recording {recording.meta.path} carries no profile; open it with proprio_logs.open_recording."
        )
    return prof


def _split(recording: Recording) -> tuple[Recording, dict]:
    """The recording with its profile's streams only, and the others (the analyses' extras)."""
    own = {s.name for s in _profile(recording).sensors}
    extra = {k: v for k, v in recording.streams.items() if k not in own}
    return (
        (replace(recording, streams={k: v for k, v in recording.streams.items() if k in own}), extra)
        if extra
        else (recording, {})
    )


def fuse(recording: Recording, *, rate_hz: float | None = None) -> FusedFrame:
    """The recording on one time grid (its profile's rate unless ``rate_hz``)."""
    from proprio_logs.fusion import fuse as fuse_stage

    return fuse_stage(_split(recording)[0], _profile(recording), rate_hz=rate_hz)


def label(recording: Recording, *, model: Path | str | None = None, online: bool = False) -> LabelResult:
    """Label every grid step: with ``model`` (its embedded profile must be the recording's), or
    the shipped model of the recording's profile (centred; causal with ``online``)."""
    from proprio_logs.analyze.label import label_opened, resolve_model
    from proprio_logs.learn.inference import load_model

    prof = _profile(recording)
    model_path, prof = resolve_model(
        recording.meta.path, model=None if model is None else Path(model), profile=prof, online=online
    )
    own, extra = _split(recording)
    return label_opened(own, prof, load_model(model_path, prof), model_path, online=online, extra_streams=extra)


def diff_control(
    recording: Recording,
    labels: LabelResult | None = None,
    *,
    model: Path | str | None = None,
    physical: bool = True,
    min_duration_s: float = 0.5,
) -> DiffResult:
    """Where the body did other than commanded: `label`'s disagreements (``labels``, else
    labelled here) weighed by the physical cross-check on the wheel streams already read."""
    from proprio_logs.analyze.control import DiffResult, body_check, drop_deviations, explained, weigh_deviations

    res = labels if labels is not None else label(recording, model=model)
    if labels is not None and not labels.extra_streams:  # labelled elsewhere: the wheels ``recording`` holds
        res = replace(res, extra_streams=_split(recording)[1])
    check = body_check(res, min_duration_s=min_duration_s) if physical else None
    res = explained(res, check)
    devs, cls = weigh_deviations(res, check, min_duration_s=min_duration_s)
    return DiffResult(res, devs, cls, None if check is None else check.deviations, drop_deviations(res.frame, devs))


def save_rrd(
    path: Path | str,
    recording: Recording,
    labels: LabelResult | None = None,
    deviations: DiffResult | Sequence[Deviation] = (),
    *,
    force: bool = False,
) -> Path:
    """One Rerun ``.rrd``: sensors, the fused heatmap, predicted and commanded lanes, deviations."""
    from proprio_logs.analyze.control import DiffResult
    from proprio_logs.export.viewer import save_rrd as save

    devs = deviations.deviations if isinstance(deviations, DiffResult) else deviations
    frame = labels.frame if labels is not None else fuse(recording)
    pred: Predictions | None = labels.predictions if labels is not None else None
    return save(Path(path), recording, frame, pred, list(devs), force=force)


@dataclass(frozen=True)
class ViewData:
    """What ``proprio-logs view`` shows of a recording: its streams, fused grid, the labels
    (None without a model) and the deviations (empty without a commanded activity), and the
    warnings met on the way, in order."""

    recording: Recording
    frame: FusedFrame
    predictions: Predictions | None
    deviations: list[Deviation]
    warnings: tuple[str, ...] = ()

    def layers(self) -> tuple[Recording, FusedFrame, Predictions | None, list[Deviation]]:
        """The arguments of `proprio_logs.export.viewer.save_rrd` and the other viewer calls."""
        return self.recording, self.frame, self.predictions, self.deviations


def load_view(
    path: Path | str,
    *,
    model: Path | str | None = None,
    profile: str | None = None,
    labels: bool = True,
    progress: Progress | None = None,
) -> ViewData:
    """Read, fuse and (with ``labels``) label a recording file for the viewer, deviations as
    ``diff-control`` finds them. Without a shipped model for its profile (no ``model`` given) it
    falls back to sensors and heatmap, and says so in ``warnings``; a given ``model`` that fails
    raises."""
    from proprio_logs.errors import ModelError

    path, model = Path(path), None if model is None else Path(model)
    warnings: list[str] = []
    if labels:
        from proprio_logs.analyze.control import diff_control as diff_stage

        try:
            result = diff_stage(path, model=model, profile=profile, progress=progress)
        except ModelError as e:
            if model is not None:
                raise
            warnings.append(f"showing sensors and heatmap only: {e}")
        else:
            res = result.label
            warnings += res.warnings
            pred = res.predictions
            if pred.commanded is None or not any(c is not None for c in pred.commanded):
                warnings.append(
                    f"{path} has no commanded activity (annotations): showing predictions only, no deviations."
                )
                return ViewData(res.recording, res.frame, pred, [], tuple(warnings))
            return ViewData(res.recording, res.frame, pred, list(result.deviations), tuple(warnings))
    return _view_unlabelled(path, model, profile, progress, warnings)


def _view_unlabelled(
    path: Path, model: Path | None, profile: str | None, progress: Progress | None, warnings: list[str]
) -> ViewData:
    """Sensors and heatmap only, for the profile ``model`` carries, else ``profile`` or the matching one."""
    from proprio_logs.analyze.label import recording_profile
    from proprio_logs.fusion import fuse as fuse_stage
    from proprio_logs.ingest import open_recording as open_stage
    from proprio_logs.profiles import load_profile

    if model is not None:
        from proprio_logs.learn.inference import open_model

        prof = open_model(model, profile).profile
        assert prof is not None  # open_model gives every model a profile
    else:
        prof = load_profile(profile) if profile is not None else recording_profile(path)
    rec = open_stage(path, prof, progress=progress)
    frame = fuse_stage(rec, prof)
    return ViewData(rec, frame, None, [], (*warnings, *rec.meta.warnings, *frame.warnings))


def train(
    recordings: Sequence[Recording | FusedFrame],
    *,
    profile: Profile | str | None = None,
    kind: str = "tcn",
    **options: object,
) -> TrainResult:
    """Train a ``kind`` model on recordings (or fused frames) of one profile (needs the ``train``
    extra); ``options`` as for `proprio_logs.learn.train.train`. Save it with
    ``result.save(path)`` or see `TrainResult`."""
    from proprio_logs.learn.train import train as train_stage
    from proprio_logs.profiles import load_profile
    from proprio_logs.types import FusedFrame

    frames = [r if isinstance(r, FusedFrame) else fuse(r) for r in recordings]
    prof = load_profile(profile) if isinstance(profile, (str, Path)) else profile
    if prof is None:
        metas = {r.meta.profile.name for r in recordings if not isinstance(r, FusedFrame) and r.meta.profile}
        if len(metas) != 1:
            raise ProfileError("train: pass profile=...; the recordings do not name one profile.")
        prof = next(r.meta.profile for r in recordings if not isinstance(r, FusedFrame) and r.meta.profile)
    return train_stage(frames, prof, kind=kind, **options)  # type: ignore[arg-type]


def evaluate(model: Path | str, recordings: Sequence[Recording | FusedFrame]) -> Evaluation:
    """Accuracy, per-class scores and confusion of ``model`` on recordings with a commanded activity."""
    from proprio_logs.learn.evaluate import evaluate as evaluate_stage
    from proprio_logs.learn.inference import open_model
    from proprio_logs.types import FusedFrame

    onnx = open_model(Path(model), None)
    frames = [r if isinstance(r, FusedFrame) else fuse(r) for r in recordings]
    return evaluate_stage(onnx, frames)[0]
