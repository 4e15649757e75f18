"""Per-sensor preprocessing: unit-range scaling, quaternion signs, Euler unwrap, causal filter."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from proprio_logs.errors import FusionError
from proprio_logs.fusion.preprocess import Preprocessor, euler_angles, quaternion_signs
from proprio_logs.profiles import load_profile, parse_profile

from .synth import assert_equal_to_rounding, yaw_quaternion


def _profile(outputs: list[dict]) -> object:
    return parse_profile({
        "name": "t", "rate_hz": 10, "classes": ["a", "b"],
        "sensors": [
            {"name": "joint", "kind": "joint_state", "topic": "/j", "names": ["A", "B"], "prefix": "j_",
             "lo": [-1.0, 0.0], "hi": [1.0, 2.0]},
            {"name": "imu", "kind": "imu", "topic": "/imu", "outputs": outputs},
        ],
    })


def _both(pre_batch: Preprocessor, pre_step: Preprocessor, t: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = pre_batch.batch(t, v)
    steps = np.stack([pre_step.step(int(ti), vi) for ti, vi in zip(t, v)])
    np.testing.assert_array_equal(np.isnan(out), np.isnan(steps))
    assert_equal_to_rounding(steps, out)
    return out


def test_scaling_maps_ranges_to_unit_and_counts_clipped_values_by_attribute() -> None:
    p = _profile([{"field": "angular_velocity", "name": "W"}])
    s = p.sensor("joint")
    raw = np.array([[-1.0, 0.0], [0.0, 1.0], [1.0, 2.0], [1.5, -0.5], [-3.0, 1.0]])
    t = np.arange(5, dtype=np.int64) * 10**8
    a, b = (Preprocessor(s, ("B", "A"), period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    out = _both(a, b, t, raw[:, ::-1])  # stream columns in another order: matched by name
    np.testing.assert_array_equal(out, [[0, 0], [0.5, 0.5], [1, 1], [1, 0], [0, 0.5]])
    assert a.clipped.tolist() == [2, 1] and b.clipped.tolist() == [2, 1]
    (w,) = a.warnings(5)
    assert w == ("Sensor 'joint': readings outside the profile's lo/hi range were clipped to [0, 1]: j_A 2 of 5 "
                 "readings, j_B 1 of 5 readings. Check the profile's ranges for this robot (sign conventions differ "
                 "between data sets).")
    assert Preprocessor(s, ("A", "B"), period_ns=1e8, max_gap_ns=3e8).warnings() == []


def test_a_rare_reading_just_past_the_range_is_no_warning_but_a_far_one_is() -> None:
    """A peak current under a drag is the range at work; 1 reading at 3x the range is a unit error."""
    s = _profile([{"field": "angular_velocity", "name": "W"}]).sensor("joint")
    t = np.arange(200, dtype=np.int64) * 10**8
    raw = np.zeros((200, 2))
    raw[:, 1] = 1.0
    raw[50, 0] = 1.1  # j_A: 5% of its width beyond hi, once in 200 readings (0.5%)
    a, b = (Preprocessor(s, ("A", "B"), period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    _both(a, b, t, raw)
    assert a.clipped.tolist() == [1, 0] and b.clipped.tolist() == [1, 0]
    assert a.warnings(200) == [] and b.warnings(200) == []
    raw[60, 1] = 7.0  # j_B: 2.5 widths beyond hi: reported though it is one reading
    raw[70:73, 0] = -1.2  # j_A now 4 of 200 (2%): reported too
    a, b = (Preprocessor(s, ("A", "B"), period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    _both(a, b, t, raw)
    for pre in (a, b):
        (w,) = pre.warnings(200)
        assert "j_A 4 of 200 readings, j_B 1 of 200 readings" in w


def test_missing_stream_field_is_named() -> None:
    p = _profile([{"field": "angular_velocity", "name": "W"}])
    with pytest.raises(FusionError, match=r"Stream of sensor 'joint' lacks the field\(s\) \['B'\]"):
        Preprocessor(p.sensor("joint"), ("A",), period_ns=1e8, max_gap_ns=3e8)


def test_quaternions_sign_continuous_whatever_the_recorded_signs() -> None:
    rng = np.random.default_rng(1)
    yaw = np.linspace(0, 6 * np.pi, 400)  # three full turns: w changes sign on its own
    q_true = yaw_quaternion(yaw)
    q = q_true * rng.choice([-1.0, 1.0], 400)[:, None]
    q[50] = np.nan
    out = q * quaternion_signs(q)[:, None]
    fin = np.isfinite(out).all(axis=1)
    # continuous: consecutive finite readings never point to opposite hemispheres
    qf = out[fin]
    assert (np.einsum("ij,ij->i", qf[1:], qf[:-1]) > 0).all()
    # and it is the true (smooth) quaternion path up to one global sign
    np.testing.assert_allclose(out[fin], q_true[fin] * np.sign(q_true[0, 0]), atol=1e-12)
    p = load_profile("pepper")
    imu = p.sensor("imu")
    fields = imu.raw_fields
    v = np.zeros((400, len(fields)))
    for k, c in enumerate("wxyz"):
        v[:, fields.index(f"orientation.{c}")] = q[:, k]
    t = np.arange(400, dtype=np.int64) * 10**8
    a, b = (Preprocessor(imu, fields, period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    res = _both(a, b, t, v)
    cols = [imu.attributes.index(f"BaseOrientation{c}") for c in "WXYZ"]
    np.testing.assert_array_equal(res[:, cols][fin], out[fin])


def test_euler_angles_unwrapped_yaw_and_known_roll_pitch() -> None:
    half = np.pi / 8
    roll_q = np.array([[np.cos(half), np.sin(half), 0, 0]])
    np.testing.assert_allclose(euler_angles(roll_q), [[np.pi / 4, 0, 0]], atol=1e-15)
    pitch_q = np.array([[np.cos(half), 0, np.sin(half), 0]]) * 2.0  # not unit: normalised
    np.testing.assert_allclose(euler_angles(pitch_q), [[0, np.pi / 4, 0]], atol=1e-15)
    p = _profile([{"field": "orientation", "name": "Angle", "transform": "euler"}])
    imu = p.sensor("imu")
    yaw = np.linspace(0, 5 * np.pi, 300)
    q = yaw_quaternion(yaw) * np.where(np.arange(300) % 3 == 0, -1.0, 1.0)[:, None]
    t = np.arange(300, dtype=np.int64) * 5 * 10**7
    a, b = (Preprocessor(imu, imu.raw_fields, period_ns=5e7, max_gap_ns=1.5e8) for _ in range(2))
    out = _both(a, b, t, q)
    np.testing.assert_allclose(out[:, 2], yaw, atol=1e-9)  # past +-pi without a jump
    np.testing.assert_allclose(out[:, :2], 0, atol=1e-12)


def _accel_profile(cutoff: float = 0.3):
    return _profile([
        {"field": "linear_acceleration", "name": "High", "transform": "high", "cutoff_hz": cutoff},
        {"field": "linear_acceleration", "name": "Low", "transform": "low", "cutoff_hz": cutoff},
    ])


def test_lowpass_is_causal_butterworth_and_high_is_the_rest() -> None:
    imu = _accel_profile().sensor("imu")
    n = 600
    t = np.arange(n, dtype=np.int64) * 10**8
    acc = np.zeros((n, 3))
    acc[:, 2] = 9.81
    acc[300:, 0] = 1.0  # a step at reading 300
    a, b = (Preprocessor(imu, imu.raw_fields, period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    out = _both(a, b, t, acc)
    high, low = out[:, :3], out[:, 3:]
    np.testing.assert_allclose(high + low, acc, atol=1e-12)
    # steady state from the first reading: gravity passes the low part, nothing in the high part
    np.testing.assert_allclose(low[:, 2], 9.81, atol=1e-9)
    np.testing.assert_allclose(high[:300], 0, atol=1e-9)
    # causal: nothing moves before the step; afterwards the low part follows scipy's filter
    bb, aa = signal.butter(2, 0.3, fs=10.0)
    ref = signal.lfilter(bb, aa, acc[300:, 0], zi=signal.lfilter_zi(bb, aa) * 0.0)[0]
    np.testing.assert_allclose(low[300:, 0], ref, atol=1e-12)
    assert abs(low[-1, 0] - 1.0) < 1e-3 and high[300, 0] > 0.9


def test_lowpass_restarts_after_a_gap_and_after_nan() -> None:
    imu = _accel_profile().sensor("imu")
    t = np.concatenate([np.arange(100), np.arange(200, 300)]).astype(np.int64) * 10**8
    acc = np.zeros((200, 3))
    acc[100:, 1] = 5.0  # new level after the 10 s gap
    acc[150, 0] = np.nan
    a, b = (Preprocessor(imu, imu.raw_fields, period_ns=1e8, max_gap_ns=3e8) for _ in range(2))
    out = _both(a, b, t, acc)
    low = out[:, 3:]
    np.testing.assert_allclose(low[100:150, 1], 5.0, atol=1e-9)  # restarted at the new level, no ramp
    assert np.isnan(out[150]).all()
    np.testing.assert_allclose(low[151:, 1], 5.0, atol=1e-9)


def test_cutoff_above_nyquist_is_refused() -> None:
    imu = _accel_profile(cutoff=8.0).sensor("imu")
    with pytest.raises(FusionError, match=r"cutoff_hz 8.0 must be below half the sensor's rate \(10 Hz / 2\)"):
        Preprocessor(imu, imu.raw_fields, period_ns=1e8, max_gap_ns=3e8)
