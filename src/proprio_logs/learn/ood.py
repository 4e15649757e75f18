"""Is a recording like the data a model was trained on? Training statistics and their score.

A model file may carry `TrainingStats` (JSON under the ONNX metadata property
``proprio_logs.training_stats``): per input attribute the quantiles of the valid training rows
(raw fused units, before the model's scaler) and, for models that export them (TCNs), the
network's penultimate features (`FeatureStats`). The attribute score catches values a training
recording never took (an IMU mounted at another angle, a sensor with another gain or offset); the
feature score also a new combination of familiar values (a body that does not lean when it
drives). A recording is flagged when either flags more than its share of windows or steps.
Torch-free and onnxruntime-free (numpy only). The scores, and how their thresholds were set:
docs/calibration.md ("learn/ood.py").
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from proprio_logs.errors import ModelError
from proprio_logs.learn.windows import window_rows
from proprio_logs.types import FusedFrame

STATS_KEY = "proprio_logs.training_stats"
STATS_VERSION = 1
QUANTILES = (0.001, 0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99, 0.999)
MIN_WIDTH_SD = 1.0
MIN_WIDTH_REL = 0.02
THRESHOLD = 0.5
"""Default window threshold: on average over the window, half a training width outside the
training's extreme quantiles in at least one attribute (calibrated in tests/learn/test_ood.py)."""
WARN_SHARE = 0.10
"""A recording is out of distribution when more than this share of its windows are."""
FEATURE_QUANTILE = 0.999
FEATURE_MARGIN = 1.1
SMOOTH_STEPS = 11
"""The feature threshold: this factor on the training recordings' `FEATURE_QUANTILE` step score,
each step's score the mean window distance over `SMOOTH_STEPS` (1.1 s at 10 Hz) around it. The
network has fit its training windows, so held-out ones lie a little further: the shipped
default's training recordings reach 1.10x that quantile, its held-out ones 1.18x (on at most
0.1 % of their steps), recordings beyond the training range up to 1.9x on up to 93 % of their
steps (tools/ood_calibration.py; tests/learn/test_ood_features.py)."""
FEATURE_WARN_SHARE = 0.03
"""A recording is out of distribution to the network when more than this share of its steps are:
5x the largest share of 26 held-out in-distribution Pepper recordings (0.6%; today's simulator
and randomised, 20 of them `tools/score_diff_control.py`'s clean ones). The features' step
threshold already sits above the training's 99.9% quantile, so a few percent of steps beyond
it is no chance: with the attributes' 10% (`WARN_SHARE`) it missed a servo-gain and a noise
factor beyond the training range on which the default loses 6-10 points (tools/ood_calibration.py)."""
RIDGE = 1e-3
"""Shrinkage of the feature covariance towards its mean variance (dead ReLU channels are constant)."""


@dataclass(frozen=True)
class OODScore:
    """One recording scored against a model's `TrainingStats`.

    ``per_step``: float32[n] window score at each grid step (NaN where the model's window is not
    whole); ``share``: fraction of scored windows above the threshold; ``top``: the attributes
    that differ most, as ``(attribute, sensor, mean excess)``, largest first; ``flagged``: the
    recording is out of distribution (``share > warn_share``).
    """

    per_step: np.ndarray
    share: float
    threshold: float
    warn_share: float
    top: tuple[tuple[str, str, float], ...] = ()
    n_windows: int = 0
    features: OODScore | None = None
    """The same for the network's penultimate features (`FeatureStats`; None: not scored)."""

    @property
    def attributes_flagged(self) -> bool:
        return self.n_windows > 0 and self.share > self.warn_share

    @property
    def flagged(self) -> bool:
        return self.attributes_flagged or (self.features is not None and self.features.attributes_flagged)

    @property
    def relative(self) -> np.ndarray:
        """float32[n]: per step the larger of the attribute and feature scores over their
        thresholds (above 1: out of distribution; NaN where neither is scored)."""
        r = self.per_step / np.float32(self.threshold)
        if self.features is not None and len(self.features.per_step) == len(r):
            f = self.features.per_step / np.float32(self.features.threshold)
            r = np.where(np.isnan(r), f, np.where(np.isnan(f), r, np.maximum(r, f)))
        return r.astype(np.float32)

    def without(self, steps: np.ndarray) -> OODScore:
        """The verdict over the scored steps outside bool[n] ``steps`` (an event the physics
        explains, such as a drag: unlike training, but no reason to retrain); ``per_step`` kept."""

        def share(per_step: np.ndarray, threshold: float) -> tuple[float, int]:
            keep = ~np.isnan(per_step) & ~steps
            return (float((per_step[keep] > threshold).mean()) if keep.any() else 0.0), int(keep.sum())

        a, n = share(self.per_step, self.threshold)
        feat = self.features
        if feat is not None and len(feat.per_step) == len(steps):
            f, m = share(feat.per_step, feat.threshold)
            feat = replace(feat, share=f, n_windows=m)
        return replace(self, share=a, n_windows=n, features=feat)

    def message(self) -> str:
        """The one-line warning (also when not flagged, for reports)."""
        feat = self.features
        if feat is not None and feat.attributes_flagged and not self.attributes_flagged:
            return (
                f"unlike the model's training data: {100 * feat.share:.0f}% of {feat.n_windows} windows look to the "
                "network like no activity it was trained on, though every attribute is within its training range; labels "
                "may be wrong there: for another body or way of moving, train on your robot with `proprio-logs train`; "
                "for something done to the robot (a drag, a collision), `proprio-logs diff-control` checks its physics"
            )
        names = ", ".join(f"{a} ({s})" if s else a for a, s, _ in self.top[:3]) or "no single attribute"
        sensors = sorted({s for _, s, _ in self.top[:3] if s})
        also = (
            f"; to the network {100 * feat.share:.0f}% of windows"
            if feat is not None and feat.attributes_flagged
            else ""
        )
        return (
            f"unlike the model's training data: {100 * self.share:.0f}% of {self.n_windows} windows out of "
            f"distribution, most in {names}{also}; labels may be wrong here"
            + (f" (check the {'/'.join(sensors)} mounting and calibration)" if sensors else "")
            + ": train on your robot with `proprio-logs train`"
        )


@dataclass(frozen=True)
class FeatureStats:
    """Class-conditional Gaussian of the penultimate features of the training windows.

    ``means`` float64[C, F] per class (rows of classes without a window are NaN and never
    nearest), ``precision`` float64[F, F] the inverse of the covariance shared by the classes,
    ``threshold`` the step score above which a step is out of distribution (the score: the
    window's distance to the nearest class mean, averaged over `SMOOTH_STEPS` steps around it),
    ``calibration`` the training recordings' step-score quantiles (``p50``, ``p99``, ``p999``).
    """

    means: np.ndarray
    precision: np.ndarray
    threshold: float
    calibration: dict[str, float] = field(default_factory=dict)
    warn_share: float = FEATURE_WARN_SHARE

    @classmethod
    def fit(
        cls, sequences: Sequence[tuple[np.ndarray, np.ndarray]], n_classes: int, *, margin: float = FEATURE_MARGIN
    ) -> FeatureStats:
        """From the training recordings, each as (float[n, F] per-step features, NaN where the
        window is not whole; int[n] class index per step, -1 for none). A recording that yields
        no window (shorter than the window, or no valid stretch that long: `windowless`) says
        nothing of the features and is left out; the caller notes it."""
        skip = set(windowless(sequences))
        rows = [
            (np.asarray(f, np.float64), np.asarray(y, np.int64)) for k, (f, y) in enumerate(sequences) if k not in skip
        ]
        keep = [(f[(y >= 0) & ~np.isnan(f).any(axis=1)], y[(y >= 0) & ~np.isnan(f).any(axis=1)]) for f, y in rows]
        f = np.concatenate([k[0] for k in keep]) if keep else np.zeros((0, 0))
        y = np.concatenate([k[1] for k in keep]) if keep else np.zeros(0, np.int64)
        if len(f) < 2:
            raise ModelError("Feature statistics need at least two labelled training windows.")
        means = np.full((n_classes, f.shape[1]), np.nan)
        for c in np.unique(y):
            means[c] = f[y == c].mean(axis=0)
        centred = f - means[y]
        cov = centred.T @ centred / len(f)
        cov += RIDGE * max(float(np.trace(cov)) / len(cov), 1e-12) * np.eye(len(cov))
        stats = cls(means, np.linalg.inv(cov), 1.0)
        d = np.concatenate([stats.step_scores(f_) for f_, _ in rows])
        d = d[~np.isnan(d)]
        cal = {k: float(np.quantile(d, q)) for k, q in (("p50", 0.5), ("p99", 0.99), ("p999", FEATURE_QUANTILE))}
        return cls(means, stats.precision, margin * cal["p999"], cal)

    def distance(self, features: np.ndarray) -> np.ndarray:
        """float64[m]: Mahalanobis distance of each feature row to the nearest class mean."""
        f = np.asarray(features, dtype=np.float64)
        mu = self.means[~np.isnan(self.means).any(axis=1)]
        fp = f @ self.precision
        d2 = (fp * f).sum(axis=1)[:, None] - 2.0 * fp @ mu.T + ((mu @ self.precision) * mu).sum(axis=1)[None, :]
        return np.sqrt(np.maximum(d2.min(axis=1), 0.0))

    def step_scores(self, features: np.ndarray) -> np.ndarray:
        """float64[n]: per step the mean distance of the scored windows among the `SMOOTH_STEPS`
        around it (a lone far window is noise, a run of them is not); NaN where not scored."""
        f = np.asarray(features, dtype=np.float64)
        ok = ~np.isnan(f).any(axis=1) if f.ndim == 2 and f.shape[1] else np.zeros(len(f), bool)
        d = np.zeros(len(f))
        if ok.any():
            d[ok] = self.distance(f[ok])
        k, lo = np.ones(SMOOTH_STEPS), (SMOOTH_STEPS - 1) // 2  # "same" for any length, a 7-step cycle too
        num = np.convolve(d, k)[lo : lo + len(d)]
        den = np.convolve(ok.astype(np.float64), k)[lo : lo + len(d)]
        return np.where(ok, num / np.maximum(den, 1.0), np.nan)

    def score(self, features: np.ndarray, warn_share: float | None = None) -> OODScore:
        """`step_scores` of per-step features float32[n, F] (NaN rows: not scored) and the share
        of scored steps above ``threshold``, flagged above ``warn_share`` (default: the stats')."""
        warn_share = self.warn_share if warn_share is None else warn_share
        d = self.step_scores(features)
        ok = ~np.isnan(d)
        per_step = d.astype(np.float32)
        if not ok.any():
            return OODScore(per_step, 0.0, self.threshold, warn_share)
        return OODScore(
            per_step, float((d[ok] > self.threshold).mean()), self.threshold, warn_share, n_windows=int(ok.sum())
        )

    def to_dict(self) -> dict[str, Any]:
        means = [[None if np.isnan(v) else float(v) for v in row] for row in self.means]
        return {
            "means": means,
            "precision": self.precision.tolist(),
            "threshold": self.threshold,
            "calibration": self.calibration,
            "warn_share": self.warn_share,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FeatureStats:
        means = np.asarray([[np.nan if v is None else v for v in row] for row in d["means"]], dtype=np.float64)
        precision = np.asarray(d["precision"], dtype=np.float64)
        if means.ndim != 2 or precision.shape != (means.shape[1], means.shape[1]):
            raise ValueError("penultimate feature statistics have inconsistent shapes")
        return cls(
            means,
            precision,
            float(d["threshold"]),
            {str(k): float(v) for k, v in (d.get("calibration") or {}).items()},
            float(d.get("warn_share", FEATURE_WARN_SHARE)),
        )


def windowless(sequences: Sequence[tuple[np.ndarray, np.ndarray]]) -> list[int]:
    """Indices of the (features, classes) sequences without one whole window: no row free of
    NaN, or no feature column at all (a recording of fewer steps than the window: ~24 one-second
    steps of an arm's cycle under a 31-step window)."""
    out = []
    for k, (f, _) in enumerate(sequences):
        f = np.asarray(f)
        if f.ndim != 2 or f.shape[1] == 0 or not (~np.isnan(f).any(axis=1)).any():
            out.append(k)
    return out


@dataclass(frozen=True)
class TrainingStats:
    """Per-attribute statistics of a model's training rows and the window score's calibration.

    ``mean``, ``std``: float64[d]; ``quantiles``: float64[len(levels), d] at ``levels``, over the
    valid rows of the training frames, in the raw fused units (before any scaler). ``sensors``
    maps an attribute to its profile sensor (for the warning). ``window``/``mode`` place the
    scored windows as the model places its inputs. ``calibration`` records the window scores of
    the training recordings themselves (``p50``, ``p99``, ``p999``, ``max_share``).
    """

    attributes: tuple[str, ...]
    mean: np.ndarray
    std: np.ndarray
    levels: tuple[float, ...]
    quantiles: np.ndarray
    window: int
    mode: str
    threshold: float = THRESHOLD
    warn_share: float = WARN_SHARE
    sensors: dict[str, str] = field(default_factory=dict)
    n_rows: int = 0
    recordings: tuple[str, ...] = ()
    calibration: dict[str, float] = field(default_factory=dict)
    features: str = "attributes"
    penultimate: FeatureStats | None = None
    """Statistics of the network's penultimate features (None: the model exports none)."""

    # -- fitting -------------------------------------------------------------------------
    @classmethod
    def fit(
        cls,
        frames: Sequence[FusedFrame],
        attributes: Sequence[str],
        *,
        window: int,
        mode: str,
        sensors: Mapping[str, str] | None = None,
        threshold: float = THRESHOLD,
        warn_share: float = WARN_SHARE,
    ) -> TrainingStats:
        """Statistics of the valid rows of ``frames`` (the training recordings), calibrated on them."""
        attributes = tuple(attributes)
        rows = [_rows(f, attributes)[f.valid] for f in frames if len(f)]
        x = np.concatenate(rows) if rows else np.zeros((0, len(attributes)))
        x = x[~np.isnan(x).any(axis=1)]
        if len(x) < 2:
            raise ModelError("Training statistics need at least two valid rows of training data.")
        stats = cls(
            attributes=attributes,
            mean=x.mean(axis=0),
            std=x.std(axis=0),
            levels=QUANTILES,
            quantiles=np.quantile(x, QUANTILES, axis=0),
            window=int(window),
            mode=str(mode),
            threshold=float(threshold),
            warn_share=float(warn_share),
            sensors=dict(sensors or {}),
            n_rows=int(len(x)),
            recordings=tuple(str(f.source or "") for f in frames),
        )
        scores = [stats.score(f) for f in frames if len(f)]
        w = np.concatenate([s.per_step[~np.isnan(s.per_step)] for s in scores]) if scores else np.zeros(0)
        cal = {"max_share": max((s.share for s in scores), default=0.0)}
        if len(w):
            cal |= {k: float(np.quantile(w, q)) for k, q in (("p50", 0.5), ("p99", 0.99), ("p999", 0.999))}
        return cls(**{**stats.__dict__, "calibration": cal})

    # -- scoring -------------------------------------------------------------------------
    def _bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q = self.quantiles
        lv = list(self.levels)
        lo, hi = q[lv.index(0.001)], q[lv.index(0.999)]
        width = np.maximum(q[lv.index(0.99)] - q[lv.index(0.01)], MIN_WIDTH_SD * self.std)
        width = np.maximum(width, MIN_WIDTH_REL * np.abs(q[lv.index(0.5)]))
        return lo, hi, np.maximum(width, 1e-9)

    def excess(self, x: np.ndarray) -> np.ndarray:
        """float64[n, d] per-step excess (see the module); NaN rows stay NaN."""
        lo, hi, width = self._bounds()
        x = np.asarray(x, dtype=np.float64)
        return np.maximum(0.0, np.maximum(x - hi, lo - x)) / width

    def score(self, frame: FusedFrame) -> OODScore:
        """Window scores of ``frame`` (which must hold the attributes) and the recording's verdict."""
        missing = [a for a in self.attributes if a not in frame.df.columns]
        if missing:
            raise ModelError(f"Training statistics need attributes the frame lacks: {', '.join(missing[:5])}.")
        x, starts, off = window_rows(frame, self.attributes, self.window, self.mode)  # type: ignore[arg-type]
        n, w = len(frame), self.window
        per_step = np.full(n, np.nan, dtype=np.float32)
        if len(starts) == 0:
            return OODScore(per_step, 0.0, self.threshold, self.warn_share)
        e = np.nan_to_num(self.excess(x), nan=0.0)
        c = np.vstack([np.zeros((1, e.shape[1])), np.cumsum(e, axis=0)])
        means = (c[starts + w] - c[starts]) / w  # [m, d] mean excess per window and attribute
        win = means.max(axis=1)
        per_step[starts + off] = win
        share = float((win > self.threshold).mean())
        by_attr = means.mean(axis=0)
        order = [i for i in np.argsort(-by_attr, kind="stable")[:3] if by_attr[i] > 0]
        top = tuple((self.attributes[i], self.sensors.get(self.attributes[i], ""), float(by_attr[i])) for i in order)
        return OODScore(per_step, share, self.threshold, self.warn_share, top, int(len(starts)))

    # -- storage -------------------------------------------------------------------------
    def to_json(self) -> str:
        return json.dumps(
            {
                "format_version": STATS_VERSION,
                "features": self.features,
                "attributes": list(self.attributes),
                "sensors": self.sensors,
                "mean": self.mean.tolist(),
                "std": self.std.tolist(),
                "levels": list(self.levels),
                "quantiles": self.quantiles.tolist(),
                "window": self.window,
                "mode": self.mode,
                "threshold": self.threshold,
                "warn_share": self.warn_share,
                "n_rows": self.n_rows,
                "recordings": list(self.recordings),
                "calibration": self.calibration,
                **({"penultimate": self.penultimate.to_dict()} if self.penultimate is not None else {}),
            },
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str, *, source: str = "model") -> TrainingStats:
        """Parse the property; `ModelError` naming what is malformed."""
        try:
            d = json.loads(text)
            if d.get("format_version") != STATS_VERSION:
                raise ModelError(
                    f"{source}: training statistics version {d.get('format_version')!r} is not supported "
                    f"(expected {STATS_VERSION}); retrain the model with this proprio-logs version."
                )
            attrs = tuple(str(a) for a in d["attributes"])
            stats = cls(
                attributes=attrs,
                mean=np.asarray(d["mean"], dtype=np.float64),
                std=np.asarray(d["std"], dtype=np.float64),
                levels=tuple(float(v) for v in d["levels"]),
                quantiles=np.asarray(d["quantiles"], dtype=np.float64),
                window=int(d["window"]),
                mode=str(d["mode"]),
                threshold=float(d.get("threshold", THRESHOLD)),
                warn_share=float(d.get("warn_share", WARN_SHARE)),
                sensors={str(k): str(v) for k, v in (d.get("sensors") or {}).items()},
                n_rows=int(d.get("n_rows", 0)),
                recordings=tuple(str(r) for r in d.get("recordings") or ()),
                calibration={str(k): float(v) for k, v in (d.get("calibration") or {}).items()},
                features=str(d.get("features", "attributes")),
                penultimate=FeatureStats.from_dict(d["penultimate"]) if d.get("penultimate") else None,
            )
        except ModelError:
            raise
        except (json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError) as err:
            raise ModelError(f"{source}: malformed training statistics ({type(err).__name__}: {err}).") from err
        d_ = len(attrs)
        if (
            stats.mean.shape != (d_,)
            or stats.std.shape != (d_,)
            or stats.quantiles.shape != (len(stats.levels), d_)
            or not {0.001, 0.01, 0.99, 0.999} <= set(stats.levels)
        ):
            raise ModelError(f"{source}: training statistics do not match their {d_} attributes.")
        return stats

    @classmethod
    def from_props(cls, props: Mapping[str, str], *, source: str = "model") -> TrainingStats | None:
        """The statistics in a model's metadata properties; None for a model without them."""
        text = props.get(STATS_KEY)
        return None if text is None else cls.from_json(text, source=source)


def sensor_map(profile: Any) -> dict[str, str]:
    """attribute -> the name of the profile sensor it comes from."""
    return {a: s.name for s in profile.sensors for a in s.attributes}


def _rows(frame: FusedFrame, attributes: tuple[str, ...]) -> np.ndarray:
    return frame.df.select(list(attributes)).to_numpy().astype(np.float64)
