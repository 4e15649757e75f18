"""The learned physical check's pieces: the CUSUM and change points, the body model's ONNX file,
the threshold's false-alarm rate on clean recordings it was not calibrated on."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import proprio_logs as pl
from proprio_logs.analyze.physical import WHEEL_STREAMS, body_model_for, load_body_model
from proprio_logs.analyze.physical.detector import calibrate, change_point, cusum, episodes, peak_values
from proprio_logs.analyze.physical.fit import BodyFitError, fit_body_model
from proprio_logs.analyze.physical.residuals import residuals
from proprio_logs.analyze.physical.signals import base_signals
from proprio_logs.errors import ModelError
from proprio_logs.profiles import load_profile

ROOT = Path(__file__).resolve().parents[3]


def test_cusum_is_pages_recursion() -> None:
    z = np.random.default_rng(0).normal(0.3, 1.0, 500)
    z[100] = np.nan  # no evidence: the statistic only decays
    s, start = cusum(z, 0.5)
    ref, run = np.zeros(len(z)), 0
    for i, x in enumerate(np.nan_to_num(z)):
        ref[i] = max(0.0, (ref[i - 1] if i else 0.0) + x - 0.5)
        if ref[i] <= 0:
            run = i + 1
        assert start[i] == run
    assert np.allclose(s, ref)


@pytest.mark.parametrize("ramp", [1, 5, 20])
def test_change_point_finds_a_jump_or_a_build_up_where_it_began(ramp: int) -> None:
    rng = np.random.default_rng(ramp)
    z = rng.normal(0.0, 1.0, 200)
    z[120:] += np.minimum(np.arange(80) / ramp, 1.0) * 6.0  # starts at step 120
    z[90:120] += 0.8  # a small bias first: a CUSUM run leaves zero on it
    (e,) = [e for e in episodes(z[:, None], 1.0, np.array([30.0]), 5, (1, 5, 10, 20), 20) if e.sign > 0]
    assert abs(e.onset - 120) <= 2
    assert abs(change_point(z, 60, 199, (1, 5, 10, 20)) - 120) <= 2


def test_calibration_reads_an_exponential_tail_at_the_target_rate() -> None:
    """Peaks whose counts fall as exp(-h): the threshold for 0.1/h is log(rate0 / 0.1)."""
    rng = np.random.default_rng(1)
    hours = 50.0
    peaks = rng.exponential(2.0, int(40 * hours))  # 40 runs an hour, tail exp(-h / 2)
    cal = calibrate([peaks], hours, 0.1)
    assert cal.threshold == pytest.approx(2.0 * np.log(40 / 0.1), rel=0.15)
    assert cal.rate(cal.threshold) == pytest.approx(0.1)


def test_the_shipped_body_model_reads_back_and_refuses_other_files(tmp_path) -> None:
    model = body_model_for("pepper")
    assert model is not None and model.metadata.profile_name == "pepper"
    md = model.metadata
    assert set(md.thresholds) == {"motion", "slip", "load", "force"} and md.calibration["motion"]["hours"] > 1.0
    # the geometry is physical: forward turns the front wheels opposite ways, the back one not,
    # 0.07 m wheels at +-60 degrees: 0.08 m/s forward per rad/s of that pattern, nothing sideways
    fwd = model.geometry @ np.array([1.0, 0.0, -1.0])
    assert fwd[0] == pytest.approx(0.08, abs=0.01) and abs(fwd[1]) < 0.01
    copy = model.save(tmp_path / "copy.onnx")
    again = load_body_model(copy)
    assert again.metadata == md and np.allclose(again.weights, model.weights, atol=1e-5)
    with pytest.raises(ModelError, match="not a body model"):
        load_body_model(ROOT / "models" / "pepper.onnx")
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not onnx at all")
    with pytest.raises(ModelError, match="not an ONNX model"):
        load_body_model(bad)


def test_fitting_needs_recordings_with_wheels_imu_and_command() -> None:
    with pytest.raises(BodyFitError, match="50 valid steps"):
        fit_body_model([], load_profile("pepper"))


def _signals(path: Path):
    from proprio_logs import api

    res = api.label(api.open_recording(path))
    return base_signals(res.recording, res.profile, res.predictions)


@pytest.mark.slow
def test_a_threshold_calibrated_on_clean_recordings_holds_on_others(tmp_path) -> None:
    """Fitted on two clean recordings, calibrated for 200 false alarms an hour on four others,
    four more clean recordings (never seen) raise about that many: within the 99.9% range of a
    Poisson count of that mean (over all channels and signs, as `calibrate` counts them)."""
    pytest.importorskip("mujoco")
    from proprio_logs.sim.params import Realism
    from proprio_logs.sim.simulate import simulate

    def clean(seed: int):
        rnd = Realism(randomise=True, unit=seed % 7 + 1) if seed % 2 else Realism()
        return _signals(simulate("pepper", "script", seed, tmp_path / f"{seed}.mcap", duration_s=120.0, realism=rnd).path)

    fit = [clean(s) for s in (8801, 8802)]
    model = fit_body_model(fit, load_profile("pepper"))
    k = model.params.cusum_k
    cal_sigs, test_sigs = [clean(s) for s in range(8811, 8815)], [clean(s) for s in range(8821, 8825)]

    def peaks(sigs):
        rs = [residuals(model, s) for s in sigs]
        return [peak_values(r.z, k) for r in rs], sum(r.valid.sum() / s.rate_hz for r, s in zip(rs, sigs)) / 3600

    cal_peaks, cal_hours = peaks(cal_sigs)
    cal = calibrate(cal_peaks, cal_hours, 200.0)
    test_peaks, test_hours = peaks(test_sigs)
    count = int(sum((p > cal.threshold).sum() for p in test_peaks))
    mean = 200.0 * test_hours
    assert mean > 20
    lo, hi = mean - 3.3 * np.sqrt(mean) - 0.3 * mean, mean + 3.3 * np.sqrt(mean) + 0.3 * mean
    assert lo <= count <= hi, (count, mean)


def test_the_check_reads_only_what_the_labelling_pass_decoded() -> None:
    """Without the wheel streams read beside the profile's sensors there are no signals."""
    path = ROOT / "sample_logs" / "pepper_interference.mcap"
    if not path.exists():
        pytest.skip("sample_logs/pepper_interference.mcap absent")
    pepper = load_profile("pepper")
    rec = pl.open_recording(path, pepper)
    frame = pl.fuse(rec)
    from proprio_logs.types import Predictions

    n = len(frame)
    pred = Predictions(frame.t_ns, pepper.classes, np.full((n, 7), 1 / 7, np.float32), frame.valid,
                       tuple(frame.df["commanded"].to_list()))
    bare = replace(rec, streams={k: v for k, v in rec.streams.items() if k not in WHEEL_STREAMS}, extras={})
    assert base_signals(bare, pepper, pred) is None
    assert base_signals(rec, pepper, pred) is not None
