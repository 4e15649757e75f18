"""A sensor kind added from outside, through the registries alone, in this one file.

``scalar_sum`` (the sum of some numeric fields of any message) is a `Sensor` class registered
with `sensor_kind` (its keys, parser, rendering, stream columns and attribute) and a step
registered in `PREPROCESSORS`; ingest reads it with the built-in ``paths`` collector, and the
keys every kind has (``summary`` here) work for it unasked. The profile loads, renders to TOML
and back to the same hash, reads a real MCAP written by `RecordingWriter`, and fuses it in
batch and online.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np
import pytest

from proprio_logs.errors import ProfileError
from proprio_logs.fusion import fuse, fuse_streaming
from proprio_logs.fusion.preprocess import PREPROCESSORS
from proprio_logs.ingest import open_recording
from proprio_logs.profiles import (
    SENSOR_KINDS,
    Sensor,
    Summary,
    loads_profile,
    parse_profile,
    profile_toml,
    render_profile,
    sensor_kind,
)
from proprio_logs.profiles.kinds import Common, Resample
from proprio_logs.profiles.table import Table
from proprio_logs.writers import RecordingWriter


@dataclass(frozen=True)
class ScalarSum(Sensor):
    """One attribute: the sum of the numeric fields at ``paths``."""

    name: str
    topic: str
    paths: tuple[str, ...]
    attribute: str
    kind: str = "scalar_sum"
    resample: Resample = "interp"
    summary: Summary | None = None

    keys = ("paths", "attribute")
    preprocessor = "scalar_sum"

    @classmethod
    def parse(cls, c: Table, common: Common) -> Self:
        paths = c.str_list("paths")
        assert paths is not None
        return cls(**common, paths=paths, attribute=c.get("attribute", str, "an attribute name"))

    def table(self) -> dict[str, Any]:
        return {"paths": self.paths, "attribute": self.attribute}

    @property
    def raw_fields(self) -> tuple[str, ...]:
        return self.paths

    @property
    def value_attributes(self) -> tuple[str, ...]:
        return (self.attribute,)


class SumStep:
    """The ``scalar_sum`` preprocessor: a reading's fields summed."""

    def __init__(self, sensor: ScalarSum, *, period_ns: float, max_gap_ns: float) -> None:
        pass

    def batch(self, t_ns: np.ndarray, raw: np.ndarray) -> np.ndarray:
        return raw.sum(axis=1, keepdims=True)

    def step(self, t_ns: int, raw: np.ndarray, gap: bool) -> np.ndarray:
        return raw.sum(keepdims=True)


@pytest.fixture
def scalar_sum() -> Iterator[None]:
    sensor_kind(ScalarSum)
    PREPROCESSORS.add("scalar_sum", SumStep)
    yield
    SENSOR_KINDS.remove("scalar_sum")
    PREPROCESSORS.remove("scalar_sum")


TOML = """
name = "toy"
rate_hz = 10
classes = ["standing", "pushing"]

[annotation]
topic = "/activity/commanded"

[[sensors]]
name = "joint"
kind = "joint_state"
topic = "/joint_states"
names = ["A", "B"]
prefix = "j_"
lo = [-2.0, -2.0]
hi = [2.0, 2.0]

[[sensors]]
name = "push"
kind = "scalar_sum"
topic = "/wrench"
paths = ["wrench.force.x", "wrench.force.y", "wrench.force.z"]
attribute = "ForceSum"
summary = { window_s = 0.2, stats = ["rms"] }
"""
T0 = 1_700_000_000_000_000_000


def _write(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """6 s of joints at 50 Hz and forces at 100 Hz; the forces' times and sums."""
    rng = np.random.default_rng(7)
    joints = [(T0 + k * 20_000_000, rng.uniform(-1, 1, 2)) for k in range(300)]
    forces = [(T0 + k * 10_000_000, rng.normal(size=3)) for k in range(600)]
    events: list[tuple[int, str, str, dict[str, Any]]] = [
        (t, "/joint_states", "sensor_msgs/msg/JointState", {"name": ["B", "A"], "position": v[::-1].tolist()})
        for t, v in joints
    ]
    events += [
        (t, "/wrench", "geometry_msgs/msg/WrenchStamped", {"wrench": {"force": dict(zip("xyz", v.tolist()))}})
        for t, v in forces
    ]
    events += [(T0 + k * 1_500_000_000, "/activity/commanded", "std_msgs/msg/String",
                {"data": ("standing", "pushing")[k % 2]}) for k in range(4)]
    with RecordingWriter(path) as w:
        for t, topic, msgtype, msg in sorted(events, key=lambda e: e[0]):
            w.write(topic, msgtype, t, msg)
    return np.array([t for t, _ in forces]), np.array([v.sum() for _, v in forces])


def test_a_toy_kind_loads_renders_and_round_trips(scalar_sum: None) -> None:
    p = loads_profile(TOML)
    push = p.sensor("push")
    assert isinstance(push, ScalarSum) and push.paths[0] == "wrench.force.x"
    assert p.attributes == ("j_A", "j_B", "ForceSum", "ForceSum_rms")
    text = render_profile(p)
    assert 'kind = "scalar_sum"' in text and 'attribute = "ForceSum"' in text and "window_s = 0.2" in text
    assert loads_profile(text).hash == p.hash
    edited = dataclasses.replace(p, sensors=(p.sensors[0], dataclasses.replace(push, attribute="Push")))
    assert loads_profile(profile_toml(edited)).hash == edited.hash != p.hash
    raw = tomllib.loads(TOML)
    raw["sensors"][1]["atribute"] = "x"
    with pytest.raises(ProfileError, match=r"unknown key 'sensors\[1\]\.atribute'; did you mean 'attribute'\?"):
        parse_profile(raw, source="x")


def test_a_toy_kind_reads_and_fuses_a_real_mcap(scalar_sum: None, tmp_path: Path) -> None:
    p = loads_profile(TOML)
    t, sums = _write(tmp_path / "toy.mcap")
    rec = open_recording(tmp_path / "toy.mcap", p)
    stream = rec.streams["push"]
    assert stream.fields == p.sensor("push").raw_fields and stream.source_type == "geometry_msgs/msg/WrenchStamped"
    np.testing.assert_array_equal(stream.values.sum(axis=1), sums)
    frame = fuse(rec, p)
    ok = frame.valid
    assert frame.attributes == p.attributes and ok.sum() >= 50
    np.testing.assert_allclose(frame.matrix(("ForceSum",))[ok, 0], np.interp(frame.t_ns[ok], t, sums), atol=1e-12)
    assert np.isfinite(frame.matrix(("ForceSum_rms",))[ok]).all()
    online = fuse_streaming(rec, p)
    np.testing.assert_array_equal(online.t_ns, frame.t_ns)
    np.testing.assert_allclose(online.matrix(), frame.matrix(), rtol=0, atol=1e-12)


def test_a_kind_is_known_only_while_registered(scalar_sum: None) -> None:
    assert SENSOR_KINDS.names()[-1] == "scalar_sum"
    with pytest.raises(ProfileError, match=r"'sensors\[1\]\.kind' must be one of 'joint_state', 'imu', 'fields', 'scalar_sum'"):
        loads_profile(TOML.replace('kind = "scalar_sum"', 'kind = "scalar"'))
    SENSOR_KINDS.remove("scalar_sum")
    with pytest.raises(ProfileError, match=r"'sensors\[1\]\.kind' must be one of 'joint_state', 'imu', 'fields', got 'scalar_sum'"):
        loads_profile(TOML)


def test_kinds_register_once_and_keep_the_common_keys(scalar_sum: None) -> None:
    with pytest.raises(ValueError, match="A sensor kind named 'scalar_sum' is registered already"):
        sensor_kind(dataclasses.make_dataclass("Other", [("kind", str, dataclasses.field(default="scalar_sum"))],
                                               bases=(ScalarSum,), frozen=True))
    with pytest.raises(TypeError, match=r"keys \['topic'\] are every sensor's"):
        sensor_kind(dataclasses.make_dataclass("Bad", [("kind", str, dataclasses.field(default="bad"))],
                                               bases=(ScalarSum,), frozen=True, namespace={"keys": ("topic",)}))
    assert "bad" not in SENSOR_KINDS


def test_a_kind_without_its_preprocessor_says_which(scalar_sum: None, tmp_path: Path) -> None:
    p = loads_profile(TOML)
    _write(tmp_path / "toy.mcap")
    rec = open_recording(tmp_path / "toy.mcap", p)
    PREPROCESSORS.remove("scalar_sum")
    with pytest.raises(LookupError, match=r"No preprocessor named 'scalar_sum' is registered \(known: 'values', 'imu'"):
        fuse(rec, p)
