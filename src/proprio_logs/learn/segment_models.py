"""The segment networks and their training loops (torch; see `segments` for what each kind is).

Every module maps raw prefixes float32[B, n, d] to probabilities float32[B, C] and is exported
with a dynamic batch and length axis.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from proprio_logs.learn.models import LstmRef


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


def fit_lda(
    x: np.ndarray, y: np.ndarray, n_classes: int, *, shrinkage: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`PrefixLda`'s weights float64[L, L, d, C], biases float64[L, C] and centre float64[L, d]
    from sequences float[m, L, d]: for each n, the class means of the first n readings (flattened)
    and their pooled within-class covariance, shrunk by ``shrinkage`` towards its mean variance
    (so that its n * d dimensions can be estimated from m sequences)."""
    m, length, d = x.shape
    weights = np.zeros((length, length, d, n_classes))
    bias = np.zeros((length, n_classes))
    x = x.astype(np.float64)
    center = x.mean(axis=0)
    xc = x - center
    for n in range(1, length + 1):
        f = xc[:, :n].reshape(m, n * d)
        mu = np.stack([f[y == k].mean(axis=0) for k in range(n_classes)])
        r = f - mu[y]
        cov = r.T @ r / max(m - n_classes, 1)
        cov = (1.0 - shrinkage) * cov + shrinkage * max(float(np.trace(cov)) / (n * d), 1e-12) * np.eye(n * d)
        w = np.linalg.solve(cov, mu.T)  # (n * d, C)
        weights[n - 1, :n] = w.reshape(n, d, n_classes)
        bias[n - 1] = -0.5 * (mu * w.T).sum(axis=1)
    return weights, bias, center


def _batches(m: int, batch_size: int, gen: torch.Generator):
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
    net: LstmRef, opt, ce, X: torch.Tensor, Y: torch.Tensor, batch_size: int, gen: torch.Generator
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


def to_onnx_bytes(model: nn.Module, metadata) -> bytes:
    """Export with a dynamic batch and length axis, metadata JSON in the ``proprio_logs`` property."""
    from proprio_logs.learn import artifact

    return artifact.to_onnx_bytes(model, metadata, input_axes={0: "batch", 1: "readings"}, what="segment model")
