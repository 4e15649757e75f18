"""Training augmentation: seeded, drops whole sensor groups and single attributes, never a whole
window, and the default kinds' (noise, offset) draws are unchanged."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from proprio_logs.learn.augment import GROUPS, Augmentation, group_index  # noqa: E402
from proprio_logs.profiles import load_profile  # noqa: E402


def test_group_index_splits_the_imu_and_keeps_sensors() -> None:
    p = load_profile("pepper")
    g = group_index(p, p.attributes)
    named = p.attribute_groups()
    assert len(set(g.tolist())) == 5
    for name in GROUPS:
        idx = [p.attributes.index(a) for a in named[name]]
        assert len(set(g[idx].tolist())) == 1, name


def test_seeded_and_drops_groups() -> None:
    p = load_profile("pepper")
    groups = torch.from_numpy(group_index(p, p.attributes))
    x = torch.ones((400, 7, len(p.attributes)))
    aug = Augmentation(group_drop=0.3, attribute_drop=0.05)
    a = aug.apply(x, torch.Generator().manual_seed(3), groups)
    b = aug.apply(x, torch.Generator().manual_seed(3), groups)
    assert torch.equal(a, b)
    dropped = (a == 0).all(dim=1)  # [B, d]: a dropped value is 0 over the whole window
    for k in range(int(groups.max()) + 1):
        cols = dropped[:, groups == k]
        whole = cols.all(dim=1)
        assert 0.2 < float(whole.float().mean()) < 0.45  # group drop-out, plus some attribute drops
    assert not dropped.all(dim=1).any()  # some sensor always stays
    assert 0.25 < float(dropped.float().mean()) < 0.4


def test_gain_and_offset_per_window() -> None:
    x = torch.ones((2000, 5, 3))
    groups = torch.zeros(3, dtype=torch.int64)
    a = Augmentation(gain=0.2).apply(x, torch.Generator().manual_seed(0), groups)
    assert torch.allclose(a, a[:, :1, :].expand_as(a))  # one gain per window and attribute
    assert float(torch.log(a).std()) == pytest.approx(0.2, rel=0.1)


def test_noise_offset_draws_match_the_plain_recipe() -> None:
    """(noise, offset) alone draw as train() always did: noise per value, then offset per window."""
    x = torch.zeros((10, 4, 3))
    g = torch.Generator().manual_seed(5)
    want = x + 0.1 * torch.randn(x.shape, generator=g) + 0.3 * torch.randn((10, 1, 3), generator=g)
    got = Augmentation(0.1, 0.3).apply(x, torch.Generator().manual_seed(5), torch.zeros(3, dtype=torch.int64))
    assert np.array_equal(got.numpy(), want.numpy())
