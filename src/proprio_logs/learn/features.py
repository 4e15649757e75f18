"""A sequence network's penultimate features (training side, torch): in the exported graph and for statistics.

The last convolution layer's output at a window's final step (float32[channels], after ReLU) is
what the classifier's one linear layer reads: a recording unlike the training data in a way no
single attribute shows (a body that does not lean when it drives) lands elsewhere in this space.
`WithFeatures` exports it beside the probabilities; `penultimate` computes it for training
windows, whose class-conditional statistics `ood.FeatureStats` keeps.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from proprio_logs.learn.models import Exported, SequenceNet


class WithFeatures(nn.Module):
    """An `Exported` `models.SequenceNet` (the TCNs) over R >= W rows: ``proba`` float32[N, C] (the last window's),
    ``proba_seq`` float32[N, R - W + 1, C] and ``features_seq`` float32[N, R - W + 1, channels],
    every window's probabilities and penultimate features from one pass (unpadded convolutions:
    step k of the last layer sees exactly rows k .. k + W - 1)."""

    def __init__(self, exported: Exported) -> None:
        super().__init__()
        if not isinstance(exported.net, SequenceNet):
            raise TypeError("WithFeatures needs an exported SequenceNet (steps and fc)")
        self.exported = exported

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        e = self.exported
        net = e.net
        assert isinstance(net, SequenceNet)
        scaled = (x - e.get_buffer("mean")) / e.get_buffer("scale")
        h = net.steps(scaled)  # (N, R - W + 1, channels)
        seq = torch.softmax(net.fc(h), dim=-1)
        return seq[:, -1], seq, h


def penultimate(net: nn.Module, xs: torch.Tensor, batch: int = 4096) -> np.ndarray | None:
    """float32[m, channels] features of scaled windows ``xs`` float32[m, W, d] (eval mode, no
    gradient); None for a network that is no `models.SequenceNet`."""
    if not isinstance(net, SequenceNet) or not isinstance(net, nn.Module):
        return None
    was = net.training
    net.eval()
    with torch.no_grad():
        out = [net.steps(xs[i : i + batch])[:, -1] for i in range(0, len(xs), batch)]
    net.train(was)
    return torch.cat(out).numpy().astype(np.float32) if out else np.zeros((0, 0), np.float32)
