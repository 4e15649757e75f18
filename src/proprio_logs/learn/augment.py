"""Training-time augmentation of scaled windows, against cues only one robot or simulator gives.

Per window (all in scaled units, where 0 is the training mean): Gaussian noise per value; per
attribute a constant offset and a gain about the mean (another robot's sensor bias and
calibration, another body's amplitude of motion); drop-out of single attributes and of whole
sensor groups (set to 0: a sensor that reads otherwise or not at all), so that no attribute or
sensor decides alone. Every draw comes from the caller's seeded torch generator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from proprio_logs.errors import ModelError

GROUPS = ("orientation", "angular_velocity", "acceleration", "joint", "current")
"""Drop-out groups, finest first: an attribute belongs to the first profile group that holds it
(an IMU's parts drop apart: a mis-mounted accelerometer leaves the gyro)."""


@dataclass(frozen=True)
class Augmentation:
    """Strengths: ``noise`` sd per value; ``offset`` sd of a constant per window and attribute;
    ``gain`` sd of the log gain per window and attribute; ``attribute_drop`` and ``group_drop``
    the probability that one attribute, or one sensor group, of a window is dropped."""

    noise: float = 0.0
    offset: float = 0.0
    gain: float = 0.0
    attribute_drop: float = 0.0
    group_drop: float = 0.0

    @property
    def active(self) -> bool:
        return any(v > 0 for v in asdict(self).values())

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def apply(self, xb: Any, rng: Any, groups: Any) -> Any:
        """``xb`` float32[B, W, d] augmented (a new tensor); ``groups`` int64[d] each attribute's
        group index (`group_index`); ``rng`` a `torch.Generator`."""
        import torch

        b, _, d = xb.shape
        if self.gain:
            xb = xb * torch.exp(self.gain * torch.randn((b, 1, d), generator=rng))
        if self.noise:
            xb = xb + self.noise * torch.randn(xb.shape, generator=rng)
        if self.offset:
            xb = xb + self.offset * torch.randn((b, 1, d), generator=rng)
        drop = torch.zeros((b, d), dtype=torch.bool)
        if self.attribute_drop:
            drop |= torch.rand((b, d), generator=rng) < self.attribute_drop
        if self.group_drop:
            n_groups = int(groups.max()) + 1
            g = torch.rand((b, n_groups), generator=rng) < self.group_drop
            g[g.all(dim=1)] = False  # never a window without any sensor
            drop |= g[:, groups]
        if bool(drop.any()):
            xb = xb.masked_fill(drop[:, None, :], 0.0)
        return xb


def group_index(profile: Any, attributes: Sequence[str]) -> np.ndarray:
    """int64[d]: for each attribute, the index of its drop-out group (`GROUPS` present in the
    profile, then its sensor's name for any attribute in none of them)."""
    named = profile.attribute_groups()
    sensor = {a: s.name for s in profile.sensors for a in s.attributes}
    keys: list[str] = []
    out = []
    for a in attributes:
        key = next((g for g in GROUPS if a in named.get(g, ())), sensor.get(a, a))
        if key not in keys:
            keys.append(key)
        out.append(keys.index(key))
    return np.asarray(out, dtype=np.int64)


def as_augmentation(value: tuple[float, float] | Augmentation) -> Augmentation:
    """A model kind's ``augment`` (a (noise, offset) pair or an `Augmentation`) as an `Augmentation`."""
    return value if isinstance(value, Augmentation) else Augmentation(*value)


def plain(value: tuple[float, float] | Augmentation) -> Augmentation:
    """Only the noise and offset of ``value``: ``train --augment plain``, the TCNs' recipe before
    `ROBUST`."""
    a = as_augmentation(value)
    return Augmentation(noise=a.noise, offset=a.offset)


ROBUST = Augmentation(noise=0.1, offset=0.3, gain=0.2, attribute_drop=0.05, group_drop=0.1)
"""The shipped models' recipe (tools/train_default_models.py): the TCNs' noise and offset plus
gain and drop-out."""

AUGMENTATIONS = ("plain", "robust")
"""``train --augment``'s names."""


def named_augmentation(name: str, kind_default: tuple[float, float] | Augmentation) -> Augmentation:
    """``train --augment NAME``: "plain", the kind's noise and offset alone; "robust", `ROBUST`."""
    if name not in AUGMENTATIONS:
        raise ModelError(f"unknown augmentation {name!r}: use one of {', '.join(AUGMENTATIONS)}.", param="augment")
    return ROBUST if name == "robust" else plain(kind_default)
