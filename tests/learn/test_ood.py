"""Out-of-distribution score: training statistics in the model, per window and per recording.

Calibration: the shipped models' held-out simulated recordings score 0 % out of distribution
(printed by tools/ood_calibration.py); here the shipped Pepper sample stays silent and the
same recording seen through a rotated IMU, a current sensor with 3x gain or a joint offset far
outside the training range is flagged, naming the sensor.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import onnx
import polars as pl
import pytest
from typer.testing import CliRunner

from proprio_logs.cli import app
from proprio_logs.errors import ModelError
from proprio_logs.learn.inference import load_model
from proprio_logs.learn.ood import STATS_KEY, TrainingStats

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_logs" / "pepper_script.mcap"
PEPPER = ROOT / "models" / "pepper.onnx"


@pytest.fixture(scope="module")
def labelled():
    from proprio_logs import api

    return api.label(api.open_recording(SAMPLE))


def _rotate_imu(frame, deg: float):
    th = np.deg2rad(deg)
    cols = {}
    for part in ("Low", "High"):
        x, z = pl.col(f"BaseLinearAcceleration{part}X"), pl.col(f"BaseLinearAcceleration{part}Z")
        cols[f"BaseLinearAcceleration{part}X"] = np.cos(th) * x + np.sin(th) * z
        cols[f"BaseLinearAcceleration{part}Z"] = -np.sin(th) * x + np.cos(th) * z
    return dataclasses.replace(frame, df=frame.df.with_columns(**cols))


def test_shipped_models_carry_statistics() -> None:
    classifiers = [f for f in sorted((ROOT / "models").glob("*.onnx")) if not f.stem.endswith(("-body", "-arms"))]
    assert len(classifiers) >= 6  # the body models (analyze.physical) are no classifiers and carry none
    for f in classifiers:
        m = load_model(f)
        assert m.stats is not None, f.name
        assert m.stats.attributes == m.metadata.attributes
        assert m.stats.window == m.metadata.window and m.stats.mode == m.metadata.mode
        assert [Path(r).name for r in m.stats.recordings] == m.metadata.training["recordings"]
        assert m.stats.calibration["max_share"] == 0.0  # its own training recordings are in distribution


def test_in_distribution_recording_does_not_warn(labelled) -> None:
    assert labelled.ood is not None and not labelled.ood.flagged
    assert labelled.ood.share < 0.01
    assert not any("unlike the model's training data" in w for w in labelled.warnings)
    ood = labelled.predictions.ood
    assert ood is not None and ood.dtype == np.float32 and len(ood) == len(labelled.predictions)
    whole = labelled.predictions.valid & ~labelled.predictions.edge  # not the edges' padded windows
    assert np.isnan(ood[~whole]).all()  # scored exactly where the model labels from a whole window
    assert not np.isnan(ood[whole]).any()


@pytest.mark.parametrize(
    "change, sensor",
    [
        ("imu 10 deg", "imu"),
        ("current gain 3", "current"),
        ("joint offset", "joint"),
    ],
)
def test_factor_outside_training_warns(labelled, change: str, sensor: str) -> None:
    model = load_model(PEPPER)
    frame = labelled.frame
    if change.startswith("imu"):
        frame = _rotate_imu(frame, 10.0)
    elif change.startswith("current"):
        cur = [a for a in frame.attributes if a.startswith("c_")]
        frame = dataclasses.replace(frame, df=frame.df.with_columns(**{a: 0.5 + 3.0 * (pl.col(a) - 0.5) for a in cur}))
    else:
        frame = dataclasses.replace(frame, df=frame.df.with_columns(j_HeadYaw=pl.col("j_HeadYaw") + 0.5))
    score = model.ood(frame)
    assert score.flagged and score.share > 0.9
    assert score.top[0][1] == sensor
    msg = score.message()
    assert "\n" not in msg and "proprio-logs train" in msg and score.top[0][0] in msg
    assert f"{100 * score.share:.0f}% of {score.n_windows} windows" in msg


def test_small_imu_tilt_is_not_flagged(labelled) -> None:
    """Below the calibration: 3 degrees costs the shipped model about 9 points, flagged share stays < 25 %."""
    score = load_model(PEPPER).ood(_rotate_imu(labelled.frame, 3.0))
    assert 0.0 < score.share < 0.25


def test_statistics_round_trip_and_errors(labelled) -> None:
    st = load_model(PEPPER).stats
    again = TrainingStats.from_json(st.to_json())
    np.testing.assert_array_equal(again.quantiles, st.quantiles)
    assert again.attributes == st.attributes and again.sensors == st.sensors
    d = json.loads(st.to_json())
    with pytest.raises(ModelError, match="do not match their 50 attributes"):
        TrainingStats.from_json(json.dumps({**d, "mean": d["mean"][:3]}), source="m.onnx")
    with pytest.raises(ModelError, match="m.onnx: malformed training statistics"):
        TrainingStats.from_json(json.dumps({k: v for k, v in d.items() if k != "quantiles"}), source="m.onnx")
    with pytest.raises(ModelError, match="version 9 is not supported"):
        TrainingStats.from_json(json.dumps({**d, "format_version": 9}), source="m.onnx")


def test_fit_on_training_rows(labelled) -> None:
    f = labelled.frame
    attrs = ("j_HeadYaw", "BaseLinearAccelerationLowX")
    st = TrainingStats.fit([f], attrs, window=5, mode="causal", sensors={"j_HeadYaw": "joint"})
    x = f.df.filter(pl.col("valid")).select(attrs).to_numpy()
    np.testing.assert_allclose(st.mean, x.mean(axis=0))
    np.testing.assert_allclose(st.quantiles[st.levels.index(0.5)], np.quantile(x, 0.5, axis=0))
    assert st.n_rows == len(x) and st.calibration["max_share"] == 0.0
    with pytest.raises(ModelError, match="lacks: c_HeadYaw"):
        TrainingStats.fit([f], ("c_HeadYaw",), window=5, mode="causal").score(
            dataclasses.replace(f, df=f.df.drop("c_HeadYaw"))
        )


def test_trained_model_carries_statistics(trained, tmp_path: Path) -> None:
    from proprio_logs.learn.artifact import save_model

    res = trained["tcn"]
    assert isinstance(res.stats, TrainingStats) and res.stats.window == res.metadata.window
    m = load_model(save_model(res.model, res.metadata, tmp_path / "m.onnx", res.stats))
    assert m.stats is not None and m.stats.n_rows == res.stats.n_rows


@pytest.fixture(scope="module")
def narrow_model(tmp_path_factory) -> Path:
    """The shipped Pepper model whose statistics say j_HeadYaw was trained 0.5 higher: the sample
    is then out of distribution for it (the weights are the shipped ones)."""
    proto = onnx.load(str(PEPPER))
    for p in proto.metadata_props:
        if p.key == STATS_KEY:
            d = json.loads(p.value)
            k = d["attributes"].index("j_HeadYaw")
            for row in d["quantiles"]:
                row[k] += 0.5
            p.value = json.dumps(d)
    out = tmp_path_factory.mktemp("ood") / "narrow.onnx"
    onnx.save(proto, str(out))
    return out


def test_cli_warns_in_label_diff_control_and_view(narrow_model: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    for args in (
        ["label", str(SAMPLE), "-m", str(narrow_model), "-o", str(tmp_path / "l.parquet")],
        ["diff-control", str(SAMPLE), "-m", str(narrow_model)],
        ["view", str(SAMPLE), "-m", str(narrow_model), "-o", str(tmp_path / "v.rrd")],
    ):
        r = runner.invoke(app, args)
        assert r.exit_code in (0, 1), r.output
        lines = [ln for ln in r.output.splitlines() if "unlike the model's training data" in ln]
        assert len(lines) == 1, (args[0], r.output)
        assert "j_HeadYaw (joint)" in lines[0] and "proprio-logs train" in lines[0]
    table = pl.read_parquet(tmp_path / "l.parquet")
    assert table["ood"].dtype == pl.Float32 and table["ood"].drop_nulls().min() > 1.0
    assert table.filter(~pl.col("valid"))["ood"].null_count() == (~table["valid"]).sum()


def test_cli_silent_in_distribution(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["label", str(SAMPLE), "-o", str(tmp_path / "l.parquet")])
    assert r.exit_code == 0, r.output
    assert "unlike the model's training data" not in r.output
    assert pl.read_parquet(tmp_path / "l.parquet")["ood"].drop_nulls().max() < 1.0


def test_rrd_has_training_fit_lane(narrow_model: Path, tmp_path: Path) -> None:
    import sys

    sys.path.insert(0, str(ROOT / "tests"))
    from export._rerun_synth import read_rrd

    from proprio_logs.export import rerun as rrx

    r = CliRunner().invoke(app, ["view", str(SAMPLE), "-m", str(narrow_model), "-o", str(tmp_path / "v.rrd")])
    assert r.exit_code == 0, r.output
    store = read_rrd(tmp_path / "v.rrd")
    assert rrx.TRAINING_FIT in store and rrx.OOD in store
    states = {s[0] for s in store[rrx.TRAINING_FIT]["temporal"].column("StateChange:state").to_pylist() if s and s[0]}
    assert states == {rrx.UNLIKE_TRAINING}
