"""The networks (torch; imported only for training and export).

Every network maps scaled windows float32[N, W, d] to logits float32[N, C]; `Exported` adds the
scaler in front and the softmax behind, which is what goes into the ONNX file.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import torch
from torch import nn

from proprio_logs.learn.kinds import check_window, model_kind


class LstmRef(nn.Module):
    """The reference method's network (thesis ch. 4.3), Keras defaults reproduced.

    LSTM(32, return sequences) -> BatchNorm -> LSTM(32) -> BatchNorm -> Dense(C); Keras
    initialisation (Glorot kernels, orthogonal recurrent weights, forget-gate bias 1) and Keras
    BatchNorm (momentum 0.99, eps 1e-3). `penalty` is the L1+L2(0.05) bias regulariser.
    """

    def __init__(self, d: int, n_classes: int, hidden: int = 32, reg: float = 0.05) -> None:
        super().__init__()
        self.reg = reg
        self.lstm1 = nn.LSTM(d, hidden, batch_first=True)
        self.bn1 = nn.BatchNorm1d(hidden, eps=1e-3, momentum=0.01)
        self.lstm2 = nn.LSTM(hidden, hidden, batch_first=True)
        self.bn2 = nn.BatchNorm1d(hidden, eps=1e-3, momentum=0.01)
        self.fc = nn.Linear(hidden, n_classes)
        for lstm in (self.lstm1, self.lstm2):
            # Keras initialises the whole (d, 4*units) kernel at once (Glorot fan-out 4*units) and
            # the whole (units, 4*units) recurrent kernel orthogonally; torch stores both transposed.
            nn.init.xavier_uniform_(lstm.weight_ih_l0)
            nn.init.orthogonal_(lstm.weight_hh_l0)
            nn.init.zeros_(lstm.bias_ih_l0)
            nn.init.zeros_(lstm.bias_hh_l0)
            lstm.bias_ih_l0.data[hidden : 2 * hidden] = 1.0  # torch gate order i, f, g, o
        nn.init.xavier_uniform_(self.fc.weight)
        nn.init.zeros_(self.fc.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, _ = self.lstm1(x)
        h = self.bn1(h.transpose(1, 2)).transpose(1, 2)
        h, _ = self.lstm2(h)
        return self.fc(self.bn2(h[:, -1]))

    def penalty(self) -> torch.Tensor:
        """0.05 * (|b|_1 + |b|_2^2) over each LSTM's effective bias (Keras keeps one bias; torch two).

        Added once to every batch's mean cross-entropy, as Keras adds regularisation losses: never
        scaled by the number of batches or windows.
        """
        total = torch.zeros(())
        for lstm in (self.lstm1, self.lstm2):
            b = lstm.bias_ih_l0 + lstm.bias_hh_l0
            total = total + self.reg * (b.abs().sum() + b.pow(2).sum())
        return total


class Dropout(nn.Module):
    """`nn.Dropout` whose training masks come from a numpy generator when one is set (``rng``).

    Drawing the mask is most of a TCN's forward pass with torch's CPU generator (mt19937, one
    draw per element); numpy's PCG64 draws 16-bit integers several times faster. An element is
    dropped when its draw is below ``round(p * 65536)`` (p = 0.1: 0.100006), kept ones are scaled
    by 1 / (1 - p). Without ``rng`` it is `nn.functional.dropout`; in eval mode the identity,
    so the exported graph holds no dropout at all.
    """

    def __init__(self, p: float) -> None:
        super().__init__()
        self.p = float(p)
        self.rng: np.random.Generator | None = None
        self._threshold = int(round(self.p * 65536))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.training or self.p == 0.0:
            return x
        if self.rng is None:
            return nn.functional.dropout(x, self.p, True)
        mask = (self.rng.integers(0, 65536, tuple(x.shape), dtype=np.uint16) >= self._threshold).astype(np.float32)
        mask *= np.float32(1.0 / (1.0 - self.p))  # one float multiply forward and backward
        return x * torch.from_numpy(mask)

    def extra_repr(self) -> str:
        return f"p={self.p}"


def seed_dropout(net: nn.Module, seed: int) -> None:
    """Give every `Dropout` of ``net`` its own numpy generator from ``seed`` (reproducible masks)."""
    drops = [m for m in net.modules() if isinstance(m, Dropout)]
    for m, s in zip(drops, np.random.SeedSequence(seed).spawn(len(drops))):
        m.rng = np.random.default_rng(s)


class Tcn(nn.Module):
    """Dilated temporal convolutions without padding: the receptive field is exactly the window.

    Kernel 3, dilations 1, 2, 4, 8 -> 31 steps (3.1 s at 10 Hz); each layer Conv -> BatchNorm ->
    ReLU -> Dropout, then Dense(C) on the single remaining step. Whether t is the window's centre
    or its last row is decided by which rows are fed (the same network serves both).
    """

    def __init__(
        self,
        d: int,
        n_classes: int,
        channels: int = 32,
        kernel: int = 3,
        dilations: tuple[int, ...] = (1, 2, 4, 8),
        dropout: float = 0.1,
    ) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        c_in = d
        for dil in dilations:
            layers += [
                nn.Conv1d(c_in, channels, kernel, dilation=dil),
                nn.BatchNorm1d(channels),
                nn.ReLU(),
                Dropout(dropout),
            ]
            c_in = channels
        self.body = nn.Sequential(*layers)
        self.fc = nn.Linear(channels, n_classes)
        self.window = 1 + (kernel - 1) * sum(dilations)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.body(x.transpose(1, 2))  # (N, C, W - receptive + 1)
        return self.fc(h[:, :, -1])

    def steps(self, x: torch.Tensor) -> torch.Tensor:
        """Penultimate features float32[N, R - W + 1, channels] of every window in R >= W rows."""
        return self.body(x.transpose(1, 2)).transpose(1, 2)  # type: ignore[no-any-return]

    def penalty(self) -> torch.Tensor:
        return torch.zeros(())


@runtime_checkable
class SequenceNet(Protocol):
    """What a kind with a sequence export (`kinds.ModelKind.sequence`) builds: ``steps`` gives the
    penultimate features of every window in its input at once (unpadded, so step k sees exactly
    rows k .. k + W - 1) and ``fc`` maps them to logits; `features.WithFeatures` exports both."""

    fc: nn.Module

    def steps(self, x: torch.Tensor) -> torch.Tensor: ...


def tcn_dilations(window: int) -> tuple[int, ...]:
    """Kernel-3 dilations whose receptive field is exactly ``window`` (odd): doubling from 1, then
    the remainder (31 gives the default 1, 2, 4, 8; 11 gives 1, 2, 2)."""
    need, out, d = (window - 1) // 2, [], 1
    while need >= d:
        out.append(d)
        need -= d
        d *= 2
    if need:
        out.append(need)
    return tuple(out)


def build_lstm_ref(d: int, n_classes: int, window: int) -> LstmRef:
    """``lstm-ref``'s builder (`kinds.ModelKind.build`): any window, the LSTM reads every step."""
    return LstmRef(d, n_classes)


def build_tcn(d: int, n_classes: int, window: int) -> Tcn:
    """The TCNs' builder (`kinds.ModelKind.build`): dilations that span exactly ``window`` (odd)."""
    net = Tcn(d, n_classes, dilations=tcn_dilations(window))
    assert net.window == window
    return net


def build(kind: str, d: int, n_classes: int, window: int | None = None) -> nn.Module:
    """A freshly initialised network of ``kind`` over ``window`` steps (default: the kind's);
    seed torch first for reproducibility."""
    spec = model_kind(kind)
    window = spec.window if window is None else window
    check_window(kind, window)
    net: nn.Module = spec.network(d, n_classes, window)
    return net


class Exported(nn.Module):
    """Raw fused windows in, class probabilities out: ``softmax(net((x - mean) / scale))``.

    The StandardScaler is folded in as the graph's first ops, so the ONNX file is self-contained.
    """

    def __init__(self, net: nn.Module, mean: np.ndarray, scale: np.ndarray) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("mean", torch.as_tensor(np.asarray(mean, np.float32)))
        self.register_buffer("scale", torch.as_tensor(np.asarray(scale, np.float32)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.softmax(self.net((x - self.mean) / self.scale), dim=-1)
