"""The segment networks and their training loops (torch; see `segments` for what each kind is).

Every module maps raw prefixes float32[B, n, d] to probabilities float32[B, C] and is exported
with a dynamic batch and length axis. Each kind's fitting (`kinds.SegmentKind.train`) is one of
the ``fit_*`` functions at the end: `kinds.SegmentData` in, the module and its training notes out.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
import torch
from threadpoolctl import threadpool_limits
from torch import nn

from proprio_logs.learn.kinds import SegmentData
from proprio_logs.learn.models import LstmRef
from proprio_logs.learn.segments import HAUSDORFF_TAU, LDA_FOLDS, LDA_SHRINKAGES, LDA_WINDOW


class HausdorffCentroids(nn.Module):
    """Nearest centroid under the symmetric Hausdorff distance between the query's n readings
    and the first n readings of each class centroid (float32[C, L, d], a graph constant)."""

    def __init__(self, centroids: np.ndarray, tau: float) -> None:
        super().__init__()
        self.register_buffer("centroids", torch.as_tensor(np.asarray(centroids, np.float32)))
        self.tau = float(tau)

    def distances(self, x: torch.Tensor) -> torch.Tensor:
        n = x.shape[1]
        c = self.centroids[:, :n]  # (C, n, d)
        d2 = (
            (x * x).sum(-1)[:, None, :, None]
            + (c * c).sum(-1)[None, :, None, :]
            - 2.0 * torch.einsum("bid,cjd->bcij", x, c)
        )
        d = torch.sqrt(torch.clamp(d2, min=0.0))  # (B, C, n, n)
        return torch.maximum(d.min(dim=3).values.max(dim=2).values, d.min(dim=2).values.max(dim=2).values)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.softmax(-self.distances(x) / self.tau, dim=-1)


class _Scaled(nn.Module):
    def __init__(self, mean: np.ndarray, scale: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(np.asarray(mean, np.float32)))
        self.register_buffer("scale", torch.as_tensor(np.asarray(scale, np.float32)))

    def scaled(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.scale


class MixedLstm(_Scaled):
    """One `LstmRef` for every prefix length: the scaled prefix padded in front with zeros to ``length``."""

    def __init__(self, net: LstmRef, mean: np.ndarray, scale: np.ndarray, length: int) -> None:
        super().__init__(mean, scale)
        self.net = net
        self.length = int(length)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        xs = self.scaled(x)
        pad = torch.zeros(1, self.length, x.shape[2])[:, : self.length - x.shape[1]].expand(x.shape[0], -1, -1)
        return torch.softmax(self.net(torch.cat([pad, xs], dim=1)), dim=-1)


class PerLengthLstm(_Scaled):
    """One `LstmRef` per length in ``lengths``; a prefix of n readings is classified by the network
    of the largest length <= n (each network reads the first of its length's readings)."""

    def __init__(self, nets: list[LstmRef], lengths: tuple[int, ...], mean: np.ndarray, scale: np.ndarray) -> None:
        super().__init__(mean, scale)
        self.nets = nn.ModuleList(nets)
        self.lengths = tuple(int(n) for n in lengths)
        self.register_buffer("length_t", torch.tensor(self.lengths, dtype=torch.int64))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        xs = self.scaled(x)
        logits = torch.stack([net(xs[:, :n]) for net, n in zip(self.nets, self.lengths)], dim=1)  # (B, K, C)
        n = torch.ones((), dtype=torch.int64) * x.shape[1]
        k = torch.clamp((self.length_t <= n).sum() - 1, min=0)
        return torch.softmax(logits.index_select(1, k.reshape(1))[:, 0], dim=-1)


class GruNet(nn.Module):
    """GRU(64) x 2 -> Linear: logits after every step, float32[B, n, C]."""

    def __init__(self, d: int, n_classes: int, hidden: int = 64) -> None:
        super().__init__()
        self.gru = nn.GRU(d, hidden, num_layers=2, batch_first=True, dropout=0.1)
        self.fc = nn.Linear(hidden, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, _ = self.gru(x)
        return self.fc(h)


class PrefixGru(_Scaled):
    """The GRU read over the n readings; the class after the last one."""

    def __init__(self, net: GruNet, mean: np.ndarray, scale: np.ndarray) -> None:
        super().__init__(mean, scale)
        self.net = net

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.softmax(self.net(self.scaled(x))[:, -1], dim=-1)


class PrefixLda(nn.Module):
    """A linear discriminant per prefix length: n readings score ``(x - m)[:, :n] . W[n-1, :n] +
    b[n-1]`` (``W`` float32[L, L, d, C], zero past its length; ``b`` float32[L, C]; ``m``
    float32[L, d] the training mean, subtracted so that float32 keeps the small score differences
    of motions that still share their start), the class posterior with equal priors as ``proba``."""

    def __init__(self, weights: np.ndarray, bias: np.ndarray, center: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("weights", torch.as_tensor(np.asarray(weights, np.float32)))
        self.register_buffer("bias", torch.as_tensor(np.asarray(bias, np.float32)))
        self.register_buffer("center", torch.as_tensor(np.asarray(center, np.float32)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        n = x.shape[1]
        k = (torch.ones((), dtype=torch.int64) * n - 1).reshape(1)
        w = self.weights.index_select(0, k)[0, :n]  # (n, d, C)
        xc = x - self.center[:n]
        return torch.softmax(torch.einsum("bnd,ndc->bc", xc, w) + self.bias.index_select(0, k), dim=-1)


def _spectrum(scatter: np.ndarray, r: np.ndarray, dof: int, gram: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """The pooled covariance ``r.T @ r / dof`` of residuals ``r`` float64[m, p] from its scatter
    (``r.T @ r``, or the Gram matrix ``r @ r.T`` if ``gram``, the smaller one for p > m): its
    eigenvalues ``lam`` [k] (the non-zero ones if ``gram``), their eigenvectors ``v`` [p, k] and
    its mean variance (trace / p)."""
    lam, u = np.linalg.eigh(scatter / dof)
    if gram:
        keep = lam > max(float(lam[-1]), 1e-300) * 1e-12
        lam, u = lam[keep], u[:, keep]
        u = (r.T @ u) / np.sqrt(lam * dof)
    lam = np.clip(lam, 0.0, None)
    return lam, u, max(float(lam.sum()) / r.shape[1], 1e-12)


def _prefix_spectra(r: np.ndarray, d: int, dof: int) -> Iterator[tuple[np.ndarray, np.ndarray, float]]:
    """`_spectrum` of the first n readings' residuals for n = 1 .. L, from residuals float64[m, L * d]:
    the scatter of n readings is a block of the first readings' one (p <= m) or, as a Gram matrix,
    the previous n's plus the n-th reading's."""
    m, ld = r.shape
    head = r[:, : min(ld, m) // d * d]
    scatter = head.T @ head
    gram: np.ndarray | None = None
    for p in range(d, ld + 1, d):
        if p <= head.shape[1]:
            yield _spectrum(scatter[:p, :p], r[:, :p], dof, False)
        else:
            blk = r[:, :p] if gram is None else r[:, p - d : p]
            gram = blk @ blk.T if gram is None else gram + blk @ blk.T
            yield _spectrum(gram, r[:, :p], dof, True)


def _lda_scores(
    spec: tuple[np.ndarray, np.ndarray, float], mu: np.ndarray, x: np.ndarray, shrinkages: Sequence[float]
) -> np.ndarray:
    """`PrefixLda`'s scores float64[S, mx, C] of rows ``x`` [mx, p] for each of the shrinkages, from
    one eigendecomposition: ``w = ((1 - s) cov + s nu I)^-1 mu.T`` on the covariance's eigenvectors
    and ``1 / (s nu)`` off their span, ``nu`` its mean variance (`fit_lda` solves for ``w`` instead)."""
    lam, v, nu = spec
    q = v.T @ mu.T  # (k, C)
    xv, xm = x @ v, x @ mu.T
    qq, mm = q * q, (mu * mu).sum(axis=1)
    out = []
    for s in shrinkages:
        dinv = 1.0 / ((1.0 - s) * lam + s * nu)
        xw = (xv * dinv) @ q + (xm - xv @ q) / (s * nu)
        mw = (qq * dinv[:, None]).sum(axis=0) + (mm - qq.sum(axis=0)) / (s * nu)
        out.append(xw - 0.5 * mw)
    return np.stack(out)


def _class_means(f: np.ndarray, y: np.ndarray, n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """Class means float64[C, p] of rows ``f`` (zero for a class without rows) and which classes have rows."""
    has = np.bincount(y, minlength=n_classes) > 0
    mu = np.zeros((n_classes, f.shape[1]))
    for k in np.flatnonzero(has):
        mu[k] = f[y == k].mean(axis=0)
    return mu, has


def fit_lda(
    x: np.ndarray, y: np.ndarray, n_classes: int, *, shrinkage: float | Sequence[float] | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`PrefixLda`'s weights float64[L, L, d, C], biases float64[L, C] and centre float64[L, d]
    from sequences float[m, L, d]: for each n, the class means of the first n readings (flattened)
    and their pooled within-class covariance, shrunk towards its mean variance by ``shrinkage``
    (one for every n or one per n, as `choose_shrinkage` picks; so that its n * d dimensions can be
    estimated from m sequences)."""
    m, length, d = x.shape
    shrink = np.broadcast_to(np.asarray(shrinkage, np.float64), (length,))
    weights = np.zeros((length, length, d, n_classes))
    bias = np.zeros((length, n_classes))
    x = x.astype(np.float64)
    center = x.mean(axis=0)
    xc = x - center
    for n in range(1, length + 1):
        s = float(shrink[n - 1])
        f = xc[:, :n].reshape(m, n * d)
        mu = np.stack([f[y == k].mean(axis=0) for k in range(n_classes)])
        r = f - mu[y]
        cov = r.T @ r / max(m - n_classes, 1)
        cov = (1.0 - s) * cov + s * max(float(np.trace(cov)) / (n * d), 1e-12) * np.eye(n * d)
        w = np.linalg.solve(cov, mu.T)  # (n * d, C)
        weights[n - 1, :n] = w.reshape(n, d, n_classes)
        bias[n - 1] = -0.5 * (mu * w.T).sum(axis=1)
    return weights, bias, center


def lda_cv_accuracy(
    x: np.ndarray,
    y: np.ndarray,
    n_classes: int,
    groups: np.ndarray,
    shrinkages: Sequence[float],
    *,
    folds: int = 7,
) -> np.ndarray:
    """Cross-validated accuracy float64[L, S] of `fit_lda` at every n and shrinkage: the sequences
    float[m, L, d] in ``folds`` folds by ``groups`` (their recordings: each held-out fold's
    recordings unseen in training; leave-one-recording-out for up to ``folds`` recordings), or by
    sequence if there is one group. A class absent from a fold's training part is never predicted."""
    m, length, d = x.shape
    x = x.astype(np.float64)
    _, g = np.unique(groups, return_inverse=True)
    fold = g % folds if g.max() > 0 else np.arange(m) % folds
    correct = np.zeros((length, len(shrinkages)))
    for k in np.unique(fold):
        tr, te = fold != k, fold == k
        center = x[tr].mean(axis=0)
        ft = (x[tr] - center).reshape(-1, length * d)
        fe = (x[te] - center).reshape(-1, length * d)
        mu, has = _class_means(ft, y[tr], n_classes)
        r = ft - mu[y[tr]]
        for n, spec in enumerate(_prefix_spectra(r, d, max(len(ft) - int(has.sum()), 1)), 1):
            sc = _lda_scores(spec, mu[:, : n * d], fe[:, : n * d], shrinkages)
            sc[:, :, ~has] = -np.inf
            correct[n - 1] += (sc.argmax(axis=-1) == y[te]).sum(axis=-1)
    return correct / m


def choose_shrinkage(
    accuracy: np.ndarray,
    shrinkages: Sequence[float],
    m: int,
    n_classes: int,
    *,
    window: int = 0,
    alpha: float = 0.05,
) -> np.ndarray:
    """Per n, float64[L]: the shrinkage of the best cross-validated ``accuracy`` float[L, S] (of ``m``
    held-out predictions each) averaged over n - ``window`` .. n + ``window`` (ties to the larger
    shrinkage); the largest where even the best at n is not above chance (1 / ``n_classes``,
    one-sided exact binomial test at ``alpha``): the first n readings carry nothing the
    discriminant can learn, and it falls back to the nearest class mean."""
    from scipy.stats import binomtest

    acc = np.asarray(accuracy, np.float64)
    grid = np.asarray(shrinkages, np.float64)
    order = np.argsort(grid)[::-1]  # largest first: argmax keeps the first of ties
    out = np.empty(len(acc))
    for i in range(len(acc)):
        near = acc[max(0, i - window) : i + window + 1].mean(axis=0)
        best = order[int(np.argmax(np.round(near[order], 12)))]
        hits = int(round(float(acc[i].max()) * m))
        above = binomtest(hits, m, 1.0 / n_classes, alternative="greater").pvalue < alpha
        out[i] = grid[best] if above else grid.max()
    return out


def _batches(m: int, batch_size: int, gen: torch.Generator) -> Iterator[torch.Tensor]:
    perm = torch.randperm(m, generator=gen)
    for i in range(0, m, batch_size):
        b = perm[i : i + batch_size]
        if len(b) >= 2:  # BatchNorm needs two samples
            yield b


def fit_fixed(
    xs: np.ndarray,
    y: np.ndarray,
    n_classes: int,
    *,
    epochs: int,
    batch_size: int,
    seed: int,
    history: list[float],
    on_epoch: Callable[[str], None] | None = None,
) -> LstmRef:
    """The method's LSTM on scaled sequences float32[m, n, d] of one length (Adam 1e-3, its regulariser)."""
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = LstmRef(xs.shape[2], n_classes)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, eps=1e-7)
    ce = nn.CrossEntropyLoss()
    X, Y = torch.from_numpy(xs), torch.from_numpy(y)
    for ep in range(epochs):
        history.append(_lstm_epoch(net, opt, ce, X, Y, batch_size, gen))
        if on_epoch:
            on_epoch(f"length {xs.shape[1]} epoch {ep + 1}/{epochs}")
    return net.eval()


def _lstm_epoch(
    net: LstmRef,
    opt: torch.optim.Optimizer,
    ce: nn.Module,
    X: torch.Tensor,
    Y: torch.Tensor,
    batch_size: int,
    gen: torch.Generator,
) -> float:
    """One pass over ``X`` in shuffled batches (cross-entropy plus the net's bias penalty); the mean loss."""
    net.train()
    total = 0.0
    for b in _batches(len(X), batch_size, gen):
        loss = ce(net(X[b]), Y[b]) + net.penalty()
        opt.zero_grad()
        loss.backward()
        opt.step()
        total += float(loss.detach()) * len(b)
    return total / len(X)


def fit_mixed(
    xs: np.ndarray,
    y: np.ndarray,
    n_classes: int,
    *,
    epochs: int,
    batch_size: int,
    seed: int,
    history: list[float],
    on_epoch: Callable[[str], None] | None = None,
    draws: int = 4,
) -> LstmRef:
    """The method's LSTM on prefixes of every length, zero-padded in front: each epoch draws
    ``draws`` random lengths per training sequence."""
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    m, length, d = xs.shape
    net = LstmRef(d, n_classes)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, eps=1e-7)
    ce = nn.CrossEntropyLoss()
    X = torch.from_numpy(xs).repeat(draws, 1, 1)
    Y = torch.from_numpy(y).repeat(draws)
    steps = torch.arange(length)[None, :]
    for ep in range(epochs):
        n = torch.randint(1, length + 1, (len(X),), generator=gen)
        idx = (steps - (length - n[:, None])).clamp(min=0)  # the first n readings moved to the end, zeros in front
        shifted = torch.gather(X, 1, idx[:, :, None].expand(-1, -1, d)) * (steps >= (length - n[:, None]))[:, :, None]
        history.append(_lstm_epoch(net, opt, ce, shifted, Y, batch_size, gen))
        if on_epoch:
            on_epoch(f"epoch {ep + 1}/{epochs}")
    return net.eval()


def fit_gru(
    xs: np.ndarray,
    y: np.ndarray,
    n_classes: int,
    *,
    epochs: int,
    seed: int,
    history: list[float],
    on_epoch: Callable[[str], None] | None = None,
    batch_size: int = 32,
    lr: float = 3e-3,
    noise: float = 0.05,
) -> GruNet:
    """The GRU with a cross-entropy at every step (every prefix length at once), Adam with cosine
    decay, Gaussian input noise ``noise`` (scaled units) and a random time stretch of +-10% per batch."""
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    m, length, d = xs.shape
    net = GruNet(d, n_classes)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(epochs, 1), eta_min=lr * 0.05)
    ce = nn.CrossEntropyLoss()
    X, Y = torch.from_numpy(xs), torch.from_numpy(y)
    for ep in range(epochs):
        net.train()
        total = 0.0
        for b in _batches(m, batch_size, gen):
            xb = X[b]
            stretch = float(torch.empty(()).uniform_(0.9, 1.1, generator=gen))
            src = torch.clamp(torch.arange(length, dtype=torch.float32) * stretch, max=length - 1)
            lo = src.floor().long()
            hi = torch.clamp(lo + 1, max=length - 1)
            w = (src - lo)[None, :, None]
            xb = xb[:, lo] * (1 - w) + xb[:, hi] * w
            xb = xb + noise * torch.randn(xb.shape, generator=gen)
            logits = net(xb)  # (B, L, C)
            loss = ce(logits.reshape(-1, n_classes), Y[b].repeat_interleave(length))
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(b)
        sched.step()
        history.append(total / m)
        if on_epoch:
            on_epoch(f"epoch {ep + 1}/{epochs}")
    return net.eval()


def _scaler(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and scale (std, 1 where constant) over every reading of the segments ``x`` [m, L, d]."""
    rows = x.reshape(-1, x.shape[2]).astype(np.float64)
    mean, std = rows.mean(axis=0), rows.std(axis=0)
    return mean, np.where(std > 1e-8, std, 1.0)


def fit_hausdorff(data: SegmentData) -> tuple[nn.Module, dict[str, Any]]:
    """``hausdorff-nn``: the element-wise mean of each class's segments as its centroid."""
    x, y = data.x, data.y
    cents = np.stack([x[y == k].mean(axis=0) for k in range(data.n_classes)])
    return HausdorffCentroids(cents, HAUSDORFF_TAU), {}


def fit_lda_prefix(data: SegmentData) -> tuple[nn.Module, dict[str, Any]]:
    """``lda-prefix``: one discriminant per n, its shrinkage chosen by cross-validation by recording."""
    x, y, n, groups = data.x, data.y, data.n_classes, data.groups
    with threadpool_limits(1, "blas"):  # one thread as torch's: faster on a busy 2-core machine, reproducible
        acc = lda_cv_accuracy(x, y, n, groups, LDA_SHRINKAGES, folds=LDA_FOLDS)
        shrink = choose_shrinkage(acc, LDA_SHRINKAGES, len(x), n, window=LDA_WINDOW)
        model = PrefixLda(*fit_lda(x, y, n, shrinkage=shrink))
    pick = [LDA_SHRINKAGES.index(float(v)) for v in shrink]
    recordings = len(set(groups.tolist()))
    return model, {
        "lda": {
            "shrinkage": [float(v) for v in shrink],
            "cv_accuracy": [round(float(a[k]), 4) for a, k in zip(acc, pick)],
            "grid": list(LDA_SHRINKAGES),
            "window": LDA_WINDOW,
            "folds": min(LDA_FOLDS, recordings) if recordings > 1 else LDA_FOLDS,
            "folds_by": "recording" if recordings > 1 else "segment",
        }
    }


def fit_lstm_mixed(data: SegmentData) -> tuple[nn.Module, dict[str, Any]]:
    """``lstm-mixed``: the method's LSTM on prefixes of every length, zero-padded in front."""
    mean, scale = _scaler(data.x)
    xs = ((data.x - mean) / scale).astype(np.float32)
    net = fit_mixed(
        xs,
        data.y,
        data.n_classes,
        epochs=data.epochs,
        batch_size=data.batch_size,
        seed=data.seed,
        history=data.history,
        on_epoch=data.on_epoch,
    )
    return MixedLstm(net, mean, scale, data.x.shape[1]), {}


def fit_lstm_per_n(data: SegmentData) -> tuple[nn.Module, dict[str, Any]]:
    """``lstm-per-n``: the method's LSTM once per prefix length in ``data.lengths``."""
    mean, scale = _scaler(data.x)
    xs = ((data.x - mean) / scale).astype(np.float32)
    nets = [
        fit_fixed(
            xs[:, :n],
            data.y,
            data.n_classes,
            epochs=data.epochs,
            batch_size=data.batch_size,
            seed=data.seed + n,
            history=data.history,
            on_epoch=data.on_epoch,
        )
        for n in data.lengths
    ]
    return PerLengthLstm(nets, data.lengths, mean, scale), {"lengths": list(data.lengths)}


def fit_gru_prefix(data: SegmentData) -> tuple[nn.Module, dict[str, Any]]:
    """``gru-prefix``: the GRU trained with a loss at every step."""
    mean, scale = _scaler(data.x)
    xs = ((data.x - mean) / scale).astype(np.float32)
    net = fit_gru(
        xs, data.y, data.n_classes, epochs=data.epochs, seed=data.seed, history=data.history, on_epoch=data.on_epoch
    )
    return PrefixGru(net, mean, scale), {}
