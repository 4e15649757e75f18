"""A body model fitted and calibrated in one step, and the ``body`` model kind that does it for ``train``.

`train_body_model` fits the linear model on some clean recordings (`fit.fit_body_model`) and
sets each residual group's CUSUM threshold on others (`detector.calibrate`, at the false-alarm
rate of `CheckParameters.false_alarms_per_h` shared among the groups): what
``tools/train_body_model.py`` and ``proprio-logs train --kind body`` both run. The kind is a
``fit`` hook of the model-kind registry (`learn.kinds`): numpy least squares, no torch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs.analyze.physical.body_model import BodyModel
from proprio_logs.analyze.physical.detector import Calibration, calibrate, peak_values
from proprio_logs.analyze.physical.fit import BodyFitError, fit_body_model
from proprio_logs.analyze.physical.residuals import residuals
from proprio_logs.analyze.physical.signals import BaseSignals, base_signals
from proprio_logs.learn.kinds import FitRequest, Fitted, ModelKind, TrainData, register_model_kind
from proprio_logs.profiles import Profile
from proprio_logs.types import Predictions, Recording

GROUPS = ("motion", "slip", "load", "force")
"""The residual groups a threshold is set for (where the model has their channels)."""


@dataclass(frozen=True)
class BodyTraining:
    """The calibrated `model`, each group's `Calibration` and clean peaks, and the hours they span."""

    model: BodyModel
    calibrations: dict[str, Calibration]
    peaks: dict[str, list[np.ndarray]]
    hours: float
    share: float
    """The false alarms per hour each group was calibrated for."""


def train_body_model(
    fit: Sequence[BaseSignals],
    calib: Sequence[BaseSignals],
    profile: Profile,
    *,
    training: dict[str, Any] | None = None,
    calib_names: Sequence[str] = (),
) -> BodyTraining:
    """Fit on ``fit``, set the thresholds on ``calib`` (other clean recordings, named ``calib_names``)."""
    model = fit_body_model(list(fit), profile, training=training)
    params = model.params
    peaks: dict[str, list[np.ndarray]] = {}
    hours = 0.0
    for sig in calib:
        r = residuals(model, sig)
        for g in GROUPS:
            cols = r.group(g)
            if len(cols):
                peaks.setdefault(g, []).append(peak_values(r.z[:, cols], params.cusum_k))
        hours += r.valid.sum() / sig.rate_hz / 3600
    if not peaks or hours <= 0:
        raise BodyFitError("no calibration recording has valid steps to set the body model's thresholds on.")
    share = params.false_alarms_per_h / len(peaks)
    try:
        cals = {g: calibrate(v, hours, share) for g, v in peaks.items()}
    except ValueError as err:  # too few clean CUSUM runs to read a tail from
        raise BodyFitError(
            f"cannot set the body model's thresholds on {hours * 60:.1f} min of calibration recordings ({err}); "
            "give more or longer clean recordings with --val.",
            param="val",
        ) from err
    info = {g: c.as_dict() for g, c in cals.items()} | {"recordings": list(calib_names)}
    model = model.with_thresholds({g: c.threshold for g, c in cals.items()}, info)
    return BodyTraining(model, cals, peaks, hours, share)


def calibration_split(request: FitRequest) -> tuple[list[Path], list[Path]]:
    """Recordings to fit on and to calibrate on: the recordings and ``--val``, or without it
    ``holdout`` of the recordings (at least one, drawn by ``seed``)."""
    recs = list(request.recordings)
    if request.val:
        return recs, list(request.val)
    if len(recs) < 2 or request.holdout <= 0:
        raise BodyFitError(
            "a body model sets its thresholds on clean recordings it was not fitted on: give them with --val, "
            "or two recordings or more with --holdout above 0.",
            param="val",
        )
    n = min(len(recs) - 1, max(1, int(round(request.holdout * len(recs)))))
    held = set(np.random.default_rng(request.seed).permutation(len(recs))[:n].tolist())
    return [p for i, p in enumerate(recs) if i not in held], [p for i, p in enumerate(recs) if i in held]


def _signals(labelled: Sequence[tuple[Recording, Predictions]], profile: Profile) -> list[BaseSignals]:
    out = []
    for rec, pred in labelled:
        sig = base_signals(rec, profile, pred)
        if sig is None:
            raise BodyFitError(
                f"{Path(rec.meta.path).name}: no wheels, IMU with orientation or commanded activity to fit a body "
                f"model on (profile {profile.name!r})."
            )
        out.append(sig)
    return out


def fit_body(request: FitRequest, data: TrainData) -> Fitted:
    """The ``body`` kind's ``fit`` hook: recordings labelled with the profile's shipped classifier
    (as diff-control labels them), fitted and calibrated by `train_body_model`."""
    fit_paths, calib_paths = calibration_split(request)
    fit = _signals(data.labelled(fit_paths, "labelling"), request.profile)
    calib = _signals(data.labelled(calib_paths, "labelling calibration"), request.profile)
    res = train_body_model(
        fit,
        calib,
        request.profile,
        training={"recordings": [p.name for p in fit_paths]},
        calib_names=[p.name for p in calib_paths],
    )
    thresholds = ", ".join(f"{g} {c.threshold:.1f}" for g, c in res.calibrations.items())
    return Fitted(
        res.model.save,
        f"body model of {res.model.metadata.n_wheels} wheels from {len(fit)} recording{'' if len(fit) == 1 else 's'}, thresholds "
        f"({thresholds}) for {res.share:.3g} false alarms/h each from {res.hours:.2f} h of {len(calib)}",
    )


BODY = register_model_kind(
    ModelKind(
        "body",
        "a wheeled base's body model for diff-control --body: least squares on clean recordings (no torch), "
        "thresholds set on --val (or --holdout) of them",
        fit=fit_body,
        torch=False,
        listed=20,
    )
)
