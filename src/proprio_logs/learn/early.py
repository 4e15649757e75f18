"""Early recognition: accuracy against the number of readings since a segment (or command) began.

For a segment model (`segments`), accuracy after n readings is over the segments of at least n
valid readings, each classified from its first n (the method's experiment 1). For a per-step
model, it is over the grid steps that are the n-th since ``commanded`` last changed, each
labelled as the model labels it: the curve's rise is the model's recognition latency.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from proprio_logs._io import atomic_path
from proprio_logs.errors import ModelError, ProprioLogsError
from proprio_logs.learn.data import labels
from proprio_logs.learn.inference import OnnxModel, _metadata, _session
from proprio_logs.learn.segments import SegmentModel, is_segment_metadata, segment_sequences, steps_since_change
from proprio_logs.types import FusedFrame

DEFAULT_STEPS = 70  # readings shown for per-step models (7 s at 10 Hz)
TABLE_READINGS = (1, 5, 10, 20, 30, 40, 45, 50, 60, 70)


@dataclass(frozen=True)
class EarlyCurve:
    """``accuracy[i]`` over ``count[i]`` segments (or steps) after ``readings[i]`` readings (NaN: none)."""

    model: str
    kind: str
    segment_model: bool
    readings: list[int]
    accuracy: list[float]
    count: list[int]
    classes: list[str]

    def to_dict(self) -> dict:
        return asdict(self)

    def at(self, n: int) -> float:
        return self.accuracy[self.readings.index(n)] if n in self.readings else float("nan")

    def first_reaching(self, level: float) -> int | None:
        """The first n from which accuracy stays >= ``level`` (None: never)."""
        acc = np.nan_to_num(np.asarray(self.accuracy, float), nan=0.0)
        below = np.flatnonzero(acc < level - 1e-12)
        if not len(below):
            return self.readings[0]
        k = int(below[-1]) + 1
        return self.readings[k] if k < len(self.readings) else None


def early_segments(model: SegmentModel, frames: Sequence[FusedFrame], *, max_n: int | None = None) -> EarlyCurve:
    """`EarlyCurve` of a `segments.SegmentModel` over the segments of ``frames`` whose label is one
    of its classes (n = 1 .. ``max_n``, default the model's longest prefix)."""
    m = model.metadata
    max_n = int(max_n or m.window)
    if not 1 <= max_n <= m.window:
        raise ModelError(f"Model {model.name} classifies 1 to {m.window} readings, got max_n = {max_n}.", param="max_n")
    seqs, labs = segment_sequences(frames, m.attributes, max_len=max_n, exclude=())
    keep = [i for i, c in enumerate(labs) if c in m.classes]
    if not keep:
        raise ModelError(
            f"None of the recordings' segments is annotated with a class of model {model.name} "
            f"({', '.join(m.classes[:4])}{' ...' if len(m.classes) > 4 else ''}); evaluate it on recordings of those motions."
        )
    seqs = [seqs[i] for i in keep]
    y = np.array([m.classes.index(labs[i]) for i in keep])
    lens = np.array([len(s) for s in seqs])
    acc, cnt = [], []
    for n in range(1, max_n + 1):
        idx = np.flatnonzero(lens >= n)
        cnt.append(int(len(idx)))
        if not len(idx):
            acc.append(float("nan"))
            continue
        p = model.predict_prefix([seqs[i] for i in idx], n)
        acc.append(float(np.mean(p.argmax(axis=1) == y[idx])))
    return EarlyCurve(model.name, m.kind, True, list(range(1, max_n + 1)), acc, cnt, list(m.classes))


def early_steps(model: OnnxModel, frames: Sequence[FusedFrame], *, max_n: int = DEFAULT_STEPS) -> EarlyCurve:
    """`EarlyCurve` of a per-step `inference.OnnxModel`: accuracy of the steps that are the n-th since
    the command changed (n = 1 .. ``max_n``), over steps the model labels and whose command is a class."""
    m = model.metadata
    ok_all, hit_all, k_all = [], [], []
    for f in frames:
        pred = model.predict(f)
        y = labels(f, m.classes)
        ok = pred.valid & (y >= 0)
        guess = np.argmax(np.nan_to_num(pred.proba, nan=-1.0), axis=1)
        ok_all.append(ok)
        hit_all.append(guess == y)
        k_all.append(steps_since_change(f))
    ok, hit, k = np.concatenate(ok_all), np.concatenate(hit_all), np.concatenate(k_all)
    acc, cnt = [], []
    for n in range(1, max_n + 1):
        sel = ok & (k == n)
        cnt.append(int(sel.sum()))
        acc.append(float(hit[sel].mean()) if sel.any() else float("nan"))
    return EarlyCurve(model.name, m.kind, False, list(range(1, max_n + 1)), acc, cnt, list(m.classes))


def is_segment_model_file(path: Path) -> bool:
    """Whether ``path`` is a segment model (`segments`) rather than a per-step one (a missing
    file is neither: the per-step loader says so)."""
    return path.is_file() and is_segment_metadata(_metadata(_session(str(path), str(path)), str(path)))


def plot_early(
    curves: Sequence[EarlyCurve], path: Path, *, title: str = "", reference: dict[str, str] | None = None
) -> Path:
    """A PNG of accuracy (%) against readings, one line per curve; needs matplotlib (extra ``plots``)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as err:
        raise ProprioLogsError("--plots needs matplotlib; install it with: pip install 'proprio-logs[plots]'.") from err
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=110)
    for c in curves:
        label = c.model if not reference else reference.get(c.model, c.model)
        ax.plot(c.readings, 100 * np.asarray(c.accuracy, float), label=label, lw=1.8)
    segment = all(c.segment_model for c in curves)
    ax.set_xlabel("readings since the segment began (10 Hz)" if segment else "grid steps since the command changed")
    ax.set_ylabel("accuracy %")
    ax.set_ylim(0, 102)
    ax.set_xlim(1, max(max(c.readings) for c in curves))
    ax.axvline(40, color="0.6", ls=":", lw=1)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    ax.set_title(title or "accuracy after n readings", fontsize=10)
    fig.tight_layout()
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)


def early_table(curve: EarlyCurve, readings: Sequence[int] = TABLE_READINGS) -> str:
    """A plain-text table of ``curve`` at ``readings`` (the CLI's output without --json)."""
    what = "segments" if curve.segment_model else "steps"
    lines = [
        f"{curve.model}: {curve.kind}, accuracy after n readings ({'since the segment began' if curve.segment_model else 'since the command changed'})",
        f"{'n':>4}  {'accuracy %':>10}  {what:>8}",
    ]
    for n in readings:
        if n in curve.readings:
            i = curve.readings.index(n)
            a = curve.accuracy[i]
            lines.append(f"{n:>4}  {'-' if a != a else f'{100 * a:.1f}':>10}  {curve.count[i]:>8}")
    full = curve.first_reaching(1.0)
    lines.append(f"100% from reading {full} on" if full else "never 100% in these readings")
    return "\n".join(lines)
