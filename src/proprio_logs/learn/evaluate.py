"""Scoring predictions like the method's study: accuracy, per-class accuracy, macro-F1, confusion.

Every number exists twice: over all labelled steps, and without the steps near a transition
(the frame's ``near_transition``), where the command and the body disagree by construction.
Steps the model gives no prediction for (window not entirely valid) are left out and counted
in ``coverage``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import polars as pl

from proprio_logs._io import atomic_path
from proprio_logs.errors import ModelError, ProprioLogsError
from proprio_logs.fusion.labels import other_annotations
from proprio_logs.learn.artifact import to_onnx_bytes
from proprio_logs.learn.data import near_transition
from proprio_logs.learn.inference import OnnxModel, model_from_bytes
from proprio_logs.learn.train import train
from proprio_logs.profiles import Profile
from proprio_logs.types import FusedFrame, Predictions

# Per-timestep accuracy (%) on the method's 3 test recordings (METHOD.md, "Published figures").
PUBLISHED: dict[str, dict[str, float]] = {
    "pepper": {"combined": 97.12, "joint": 94.32, "imu": 86.24, "current": 94.78},
    "nao": {"combined": 90.19, "joint": 90.76, "imu": 79.24, "current": 79.75, "imu+current": 84.75},
}


@dataclass(frozen=True)
class Scores:
    """Scores over ``n`` steps. ``confusion[i][j]``: steps of true class i predicted as j.

    ``macro_f1`` is the mean F1 over the classes present in the truth; ``absent`` names the
    classes with no true step, which it leaves out (a class the test set lacks is no failure of
    the model's). Per class, precision, recall and F1 are None where undefined (never predicted,
    or absent)."""

    n: int
    accuracy: float
    macro_f1: float
    per_class_accuracy: dict[str, float | None]
    per_class_n: dict[str, int]
    confusion: list[list[int]]
    absent: tuple[str, ...] = ()
    per_class_precision: dict[str, float | None] = field(default_factory=dict)
    per_class_recall: dict[str, float | None] = field(default_factory=dict)
    per_class_f1: dict[str, float | None] = field(default_factory=dict)


@dataclass(frozen=True)
class Evaluation:
    """One model on a set of recordings; ``core`` excludes near-transition steps, ``near`` has only them."""

    model: str
    classes: tuple[str, ...]
    all: Scores
    core: Scores
    coverage: float
    recordings: list[dict] = field(default_factory=list)
    near: Scores | None = None
    other_annotations_s: dict[str, float] = field(default_factory=dict)
    """Seconds per annotation that is no class: not annotated, so not scored (as in `label`)."""
    edge: Scores | None = None
    """Only the steps a centred model labelled at the recording's edges from a padded window
    (`Predictions.edge`; part of ``all``); None where the predictions do not say."""
    common_steps: int | None = None
    """Scored only on the labelled steps every compared model covers (`evaluate_together`): their
    number; None when the model was scored on all the steps it covers."""

    def to_dict(self) -> dict:
        d = asdict(self)
        d["classes"] = list(self.classes)
        return d


def score(y_true: np.ndarray, y_pred: np.ndarray, classes: Sequence[str]) -> Scores:
    """Scores of class-index arrays int64[n] (scikit-learn's metrics: F1 over the classes present
    in ``y_true``, per-class precision, recall and F1, the confusion matrix)."""
    from sklearn.metrics import confusion_matrix, f1_score, precision_recall_fscore_support

    labels = list(range(len(classes)))
    n = int(len(y_true))
    if n == 0:
        empty = [[0] * len(classes) for _ in classes]
        none: dict[str, float | None] = {c: None for c in classes}
        return Scores(
            0,
            float("nan"),
            float("nan"),
            dict(none),
            {c: 0 for c in classes},
            empty,
            tuple(classes),
            dict(none),
            dict(none),
            dict(none),
        )
    cm = confusion_matrix(y_true, y_pred, labels=labels)
    support = cm.sum(axis=1)
    present = [i for i in labels if support[i] > 0]
    f1 = f1_score(y_true, y_pred, labels=present, average="macro", zero_division=0)
    prec, rec, f1s, _ = precision_recall_fscore_support(y_true, y_pred, labels=labels, zero_division=np.nan)

    def per(values: np.ndarray) -> dict[str, float | None]:
        return {c: (None if np.isnan(v) else float(v)) for c, v in zip(classes, values)}

    return Scores(
        n=n,
        accuracy=float(np.mean(y_true == y_pred)),
        macro_f1=float(f1),
        per_class_accuracy={c: (float(cm[i, i] / support[i]) if support[i] else None) for i, c in enumerate(classes)},
        per_class_n={c: int(support[i]) for i, c in enumerate(classes)},
        confusion=cm.astype(int).tolist(),
        absent=tuple(c for i, c in enumerate(classes) if not support[i]),
        per_class_precision=per(prec),
        per_class_recall=per(np.where(support > 0, rec, np.nan)),
        per_class_f1=per(np.where(support > 0, f1s, np.nan)),
    )


def targets(pred: Predictions) -> np.ndarray:
    """int64[n] index of the commanded class per step; -1 where none or not a class."""
    lookup = {c: i for i, c in enumerate(pred.classes)}
    cmd = pred.commanded or (None,) * len(pred)
    return np.fromiter((lookup.get(c, -1) if c is not None else -1 for c in cmd), dtype=np.int64, count=len(pred))


def evaluate_predictions(
    preds: Sequence[Predictions],
    near: Sequence[np.ndarray],
    *,
    names: Sequence[str] | None = None,
    model: str = "",
    among: Sequence[np.ndarray] | None = None,
) -> Evaluation:
    """Pool the labelled, predicted steps of every recording and score them (all / core).

    ``among`` (bool[n] per recording): score only those steps, the ones every compared model
    covers (`common_steps`); coverage stays the share of labelled steps this model covers."""
    classes = tuple(preds[0].classes)
    names = list(names) if names is not None else [f"recording {i}" for i in range(len(preds))]
    yt, yp, nt, et, per_rec = [], [], [], [], []
    labelled = covered = common = 0
    other: dict[str, float] = {}
    for i, (p, nr, name) in enumerate(zip(preds, near, names)):
        y = targets(p)
        if p.commanded is not None and len(p) > 1:
            step_s = float(np.median(np.diff(p.t_ns))) / 1e9
            for lab, sec in other_annotations(p.commanded, classes, step_s).items():
                other[lab] = other.get(lab, 0.0) + sec
        has = y >= 0
        labelled += int(has.sum())
        covered += int((has & p.valid).sum())
        ok = has & p.valid & (np.asarray(among[i], bool) if among is not None else True)
        common += int(ok.sum())
        guess = np.where(ok, np.argmax(np.nan_to_num(p.proba, nan=-1.0), axis=1), -1)
        yt.append(y[ok])
        yp.append(guess[ok])
        nt.append(np.asarray(nr, bool)[ok])
        et.append(np.asarray(p.edge, bool)[ok] if p.edge is not None else np.zeros(int(ok.sum()), bool))
        acc = float(np.mean(y[ok] == guess[ok])) if ok.any() else float("nan")
        core = ok & ~np.asarray(nr, bool)
        acc_core = float(np.mean(y[core] == guess[core])) if core.any() else float("nan")
        per_rec.append({"recording": name, "n": int(ok.sum()), "accuracy": acc, "accuracy_core": acc_core})
    y_true, y_pred, near_all, edge_all = np.concatenate(yt), np.concatenate(yp), np.concatenate(nt), np.concatenate(et)
    edges_known = any(p.edge is not None for p in preds)
    return Evaluation(
        model=model or preds[0].model,
        classes=classes,
        all=score(y_true, y_pred, classes),
        core=score(y_true[~near_all], y_pred[~near_all], classes),
        coverage=covered / labelled if labelled else float("nan"),
        recordings=per_rec,
        near=score(y_true[near_all], y_pred[near_all], classes),
        other_annotations_s=dict(sorted(other.items(), key=lambda kv: -kv[1])),
        edge=score(y_true[edge_all], y_pred[edge_all], classes) if edges_known else None,
        common_steps=common if among is not None else None,
    )


def evaluate(model: OnnxModel, frames: Sequence[FusedFrame]) -> tuple[Evaluation, list[Predictions]]:
    """Predict every frame with ``model`` (`OnnxModel`) and score against ``commanded``."""
    preds = [model.predict(f) for f in frames]
    ev = evaluate_predictions(
        preds, [near_transition(f) for f in frames], names=[Path(f.source).name for f in frames], model=model.name
    )
    return ev, preds


def common_steps(preds_per_model: Sequence[Sequence[Predictions]]) -> list[np.ndarray]:
    """bool[n] per recording: the steps every model labels (``preds_per_model[k][r]``: model k's
    predictions of recording r), so that models of different kinds, windows or inputs are
    compared on the same steps, not each on its own."""
    per_rec = list(zip(*preds_per_model))
    for r, preds in enumerate(per_rec):
        if len({len(p) for p in preds}) > 1 or len({p.classes for p in preds}) > 1:
            raise ModelError(
                f"Recording {r + 1}: the compared models label grids of other lengths or other classes "
                f"({', '.join(p.model or '?' for p in preds)}); compare models of one profile and rate."
            )
    return [np.logical_and.reduce([p.valid for p in preds]) for preds in per_rec]


def evaluate_together(models: Sequence[OnnxModel], frames: Sequence[FusedFrame]) -> list[Evaluation]:
    """`evaluate` for each of ``models`` (`OnnxModel`), all scored on the steps every one of them
    covers (`common_steps`; their number is each evaluation's ``common_steps``)."""
    preds = [[m.predict(f) for f in frames] for m in models]
    among = common_steps(preds)
    near = [near_transition(f) for f in frames]
    names = [Path(f.source).name for f in frames]
    return [evaluate_predictions(p, near, names=names, model=m.name, among=among) for m, p in zip(models, preds)]


def predictions_table(pred: Predictions, near: np.ndarray) -> pl.DataFrame:
    """`Predictions.to_polars()` plus the ``near_transition`` column used for ``core`` scores."""
    return pred.to_polars().with_columns(pl.Series("near_transition", np.asarray(near, bool)))


@dataclass(frozen=True)
class AblationRow:
    """One input group of the ablation study: trained on its attributes alone."""

    group: str
    n_attributes: int
    evaluation: Evaluation
    published: float | None


ABLATION_GROUPS = (
    "combined",
    "joint",
    "current",
    "imu",
    "imu+current",
    "acceleration",
    "angular_velocity",
    "orientation",
)


def ablation_groups(profile: Profile) -> dict[str, tuple[str, ...]]:
    """Attribute sets per ablation group, from ``profile.attribute_groups()`` (absent groups skipped)."""
    g = profile.attribute_groups()
    out: dict[str, tuple[str, ...]] = {"combined": tuple(profile.attributes)}
    for name in ABLATION_GROUPS[1:]:
        parts = name.split("+")
        if all(p in g for p in parts):
            attrs = tuple(a for a in profile.attributes if any(a in g[p] for p in parts))
            if attrs:
                out[name] = attrs
    return out


def ablation(
    train_frames: Sequence[FusedFrame],
    test_frames: Sequence[FusedFrame],
    profile: Profile,
    *,
    kind: str,
    seed: int = 0,
    epochs: int | None = None,
    groups: Sequence[str] | None = None,
    on_group: Callable[[str], None] | None = None,
    on_epoch: Callable | None = None,
) -> list[AblationRow]:
    """Train a ``kind`` model per input group on ``train_frames``; evaluate on ``test_frames``.

    Reproduces the method's study (joint / current / IMU / combined, and the IMU's parts). Every
    group is scored on the steps all of them cover (`evaluate_together`): a group whose sensors
    have no gap where another's do is not scored on more steps.
    """
    trained = []
    for name, attrs in ablation_groups(profile).items():
        if groups is not None and name not in groups:
            continue
        if on_group:
            on_group(name)
        res = train(train_frames, profile, kind=kind, attributes=attrs, seed=seed, epochs=epochs, on_epoch=on_epoch)
        trained.append((name, len(attrs), model_from_bytes(to_onnx_bytes(res.model, res.metadata), f"{kind}[{name}]")))
    evs = evaluate_together([m for _, _, m in trained], test_frames) if trained else []
    return [
        AblationRow(
            name, n, dataclasses.replace(ev, model=f"{kind}[{name}]"), PUBLISHED.get(profile.name, {}).get(name)
        )
        for (name, n, _), ev in zip(trained, evs)
    ]


def plot_confusion(scores: Scores, classes: Sequence[str], path: Path, *, title: str = "") -> Path:
    """Write a confusion-matrix PNG (row-normalised colours, counts printed); needs matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as err:
        raise ProprioLogsError("--plots needs matplotlib; install it with: pip install 'proprio-logs[plots]'.") from err
    cm = np.asarray(scores.confusion, dtype=float)
    rel = cm / np.maximum(cm.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(6.5, 5.5), dpi=110)
    im = ax.imshow(rel, cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(len(classes)), classes, rotation=40, ha="right")
    ax.set_yticks(range(len(classes)), classes)
    ax.set_xlabel("predicted")
    ax.set_ylabel("commanded")
    for i in range(len(classes)):
        for j in range(len(classes)):
            if cm[i, j]:
                ax.text(
                    j,
                    i,
                    f"{int(cm[i, j])}",
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="white" if rel[i, j] > 0.5 else "black",
                )
    ax.set_title(title or f"accuracy {scores.accuracy:.2%} over {scores.n} steps", fontsize=10)
    fig.colorbar(im, ax=ax, fraction=0.046)
    fig.tight_layout()
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)
