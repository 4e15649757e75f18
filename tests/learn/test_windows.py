"""Windows of valid rows, by-recording split, scaler fitted on training rows."""

from __future__ import annotations

import numpy as np
import pytest
from fusion.synth import pepper_like, script_annotations  # tests/fusion (tests/ is on sys.path)

from proprio_logs.errors import FusionError, ModelError
from proprio_logs.fusion import fuse
from proprio_logs.learn.windows import fit_scaler, labels_at, split_by_recording, windows
from proprio_logs.profiles import load_profile


@pytest.fixture(scope="module")
def frame():
    p = load_profile("pepper")
    return fuse(pepper_like(p, 10.0, seed=7, gaps={"imu": [(4.0, 5.0)]}, annotations=script_annotations(10.0)), p)


@pytest.mark.parametrize(("mode", "lo", "hi"), [("causal", -4, 0), ("centred", -2, 2)])
def test_windows_match_a_plain_loop(frame, mode, lo, hi) -> None:
    attrs = ("j_HeadYaw", "BaseAngularVelocityZ", "c_WheelFL")
    X, idx = windows(frame, attrs, 5, mode)
    x, valid = frame.matrix(attrs), frame.valid
    expect = [t for t in range(len(x)) if t + lo >= 0 and t + hi < len(x) and valid[t + lo:t + hi + 1].all()]
    assert idx.tolist() == expect and idx.dtype == np.int64
    assert X.dtype == np.float32 and X.shape == (len(expect), 5, 3)
    for w, t in zip(X, idx):
        np.testing.assert_array_equal(w, x[t + lo:t + hi + 1].astype(np.float32))
    assert len(expect) < len(x) - 4  # the imu gap removed windows
    assert labels_at(frame, idx)[-1] == frame.df["commanded"][int(idx[-1])]


def test_even_centred_window_and_errors(frame) -> None:
    X, idx = windows(frame, ("j_HeadYaw",), 4, "centred")
    np.testing.assert_array_equal(X[0, :, 0], frame.matrix(("j_HeadYaw",))[idx[0] - 2:idx[0] + 2, 0].astype(np.float32))
    with pytest.raises(FusionError, match=r"mode must be 'causal' or 'centred', got 'future'"):
        windows(frame, ("j_HeadYaw",), 5, "future")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match=r"lacks the attribute\(s\) AngleX that the model reads; fuse the recording with the profile"):
        windows(frame, ("AngleX",), 5, "causal")


def test_split_by_recording_and_scaler_on_training_rows_only() -> None:
    p = load_profile("pepper")
    frames = [fuse(pepper_like(p, 4.0, seed=s), p) for s in range(10)]
    train, test = split_by_recording(frames, test_fraction=0.3, seed=1)
    assert len(train) == 7 and len(test) == 3
    assert {id(f) for f in train}.isdisjoint({id(f) for f in test}) and len({id(f) for f in train + test}) == 10
    assert split_by_recording(frames, test_fraction=0.3, seed=1)[1] == test  # deterministic
    shifted = [type(f)(**{**f.__dict__, "df": f.df.with_columns(f.df["c_WheelB"] + 100.0)}) for f in test]
    sc = fit_scaler(train, ("c_WheelB", "j_HeadYaw"))
    rows = np.concatenate([f.matrix(("c_WheelB", "j_HeadYaw")) for f in train])
    np.testing.assert_allclose(sc.mean_, rows.mean(axis=0))
    np.testing.assert_allclose(sc.scale_, rows.std(axis=0))
    assert sc.mean_[0] < 2  # the (shifted) test rows were not seen
    assert fit_scaler(shifted, ("c_WheelB",)).mean_[0] > 99
