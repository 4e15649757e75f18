"""Nearest class centroid under the Hausdorff distance (the method's experiment 1; numpy only).

Classifies whole sequences of readings of unequal length: a segment of a recording, or the
first n readings of a motion. A class centroid is the element-wise mean of its training
sequences, each first resampled (linear interpolation over normalised time) to the class's
median length.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from proprio_logs.errors import ModelError
from proprio_logs.types import FusedFrame


def hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Hausdorff distance between point sets float[n, d] and float[m, d] (Euclidean)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    d = np.sqrt(np.maximum(d2, 0.0))
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def resample(seq: np.ndarray, length: int) -> np.ndarray:
    """float[length, d]: ``seq`` float[n, d] linearly interpolated onto ``length`` evenly spaced points."""
    seq = np.asarray(seq, dtype=np.float64)
    if len(seq) == length:
        return seq
    if len(seq) == 1:
        return np.repeat(seq, length, axis=0)
    src = np.linspace(0.0, 1.0, len(seq))
    dst = np.linspace(0.0, 1.0, length)
    return np.stack([np.interp(dst, src, seq[:, j]) for j in range(seq.shape[1])], axis=1)


class HausdorffNN:
    """sklearn-style classifier: ``fit(sequences, labels)``, ``predict(sequences)``.

    ``prefix``: if set, centroids are built from (and queries cut to) the first ``prefix``
    readings, the method's accuracy-after-n-readings setting.
    """

    def __init__(self, prefix: int | None = None) -> None:
        self.prefix = prefix

    def _cut(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=np.float64)
        if s.ndim != 2 or len(s) == 0:
            raise ModelError(f"HausdorffNN expects non-empty sequences of shape (n, d), got {s.shape}.")
        return s[: self.prefix] if self.prefix else s

    def fit(self, sequences: Sequence[np.ndarray], labels: Sequence[str]) -> HausdorffNN:
        if len(sequences) != len(labels) or not len(sequences):
            raise ModelError(
                f"HausdorffNN.fit needs as many labels as sequences (>0), got {len(sequences)} and {len(labels)}."
            )
        seqs = [self._cut(s) for s in sequences]
        self.classes_ = tuple(sorted(set(labels)))
        cents = []
        for c in self.classes_:
            members = [s for s, lab in zip(seqs, labels) if lab == c]
            length = int(np.median([len(s) for s in members]))
            cents.append(np.mean([resample(s, length) for s in members], axis=0))
        self.centroids_ = cents
        self.n_features_in_ = seqs[0].shape[1]
        return self

    def distances(self, sequences: Sequence[np.ndarray]) -> np.ndarray:
        """float64[n, C]: Hausdorff distance of each sequence to each class centroid."""
        if not hasattr(self, "centroids_"):
            raise ModelError("HausdorffNN is not fitted; call fit(sequences, labels) first.")
        out = np.empty((len(sequences), len(self.classes_)))
        for i, s in enumerate(sequences):
            s = self._cut(s)
            if s.shape[1] != self.n_features_in_:
                raise ModelError(f"HausdorffNN was fitted on {self.n_features_in_} features, got {s.shape[1]}.")
            out[i] = [hausdorff(s, c) for c in self.centroids_]
        return out

    def predict(self, sequences: Sequence[np.ndarray]) -> np.ndarray:
        """object[n] class of the nearest centroid per sequence."""
        d = self.distances(sequences)
        return np.asarray(self.classes_, dtype=object)[d.argmin(axis=1)]


def segments(
    frame: FusedFrame, attributes: tuple[str, ...], *, min_steps: int = 3, trim_steps: int = 0
) -> tuple[list[np.ndarray], list[str]]:
    """Runs of constant ``commanded`` in a frame as sequences float[n_i, d] (valid rows only).

    ``trim_steps`` drops that many rows at both ends of each run (the blurred transitions).
    """
    x = frame.matrix(attributes)
    cmd = frame.df["commanded"].to_list()
    valid = frame.valid.astype(bool) & ~np.isnan(x).any(axis=1)
    seqs, labs = [], []
    start = 0
    for i in range(1, len(cmd) + 1):
        if i == len(cmd) or cmd[i] != cmd[start]:
            lo, hi = start + trim_steps, i - trim_steps
            rows = x[lo:hi][valid[lo:hi]]
            if cmd[start] is not None and len(rows) >= min_steps:
                seqs.append(rows)
                labs.append(cmd[start])
            start = i
    return seqs, labs
