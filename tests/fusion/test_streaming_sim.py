"""On the simulator's recordings: streaming == batch, and the lag estimate finds the motion onset."""

from __future__ import annotations

import numpy as np
import pytest

from proprio_logs.fusion import fuse, fuse_streaming
from proprio_logs.ingest import open_recording, read_labels
from proprio_logs.profiles import load_profile

from .synth import assert_equal_to_rounding


@pytest.mark.slow
def test_simulated_pepper_script(tmp_path) -> None:
    sim = pytest.importorskip("proprio_logs.sim")
    res = sim.simulate("pepper", "script", 3, tmp_path / "pepper.mcap", duration_s=45.0)
    p = load_profile("pepper")
    rec = open_recording(res.path, p)
    a, b = fuse(rec, p), fuse_streaming(rec, p)
    np.testing.assert_array_equal(a.t_ns, b.t_ns)
    assert_equal_to_rounding(b.matrix(), a.matrix())
    assert a.valid.all() and a.warnings == b.warnings == ()
    assert set(a.df["commanded"].drop_nulls().unique()) >= {"standing", "rotate_cw", "forward"}
    # The simulator starts each motion 0.05-0.2 s after its annotation and then ramps up
    # (S-curve, NAOqi-like accelerations): the onset lies after the latency and no later than
    # the ground truth calling the body moving (15% of cruise speed).
    truth = read_labels(res.path, "/ground_truth/activity")
    gt_t, gt_l = truth.t_ns, np.asarray(truth.labels)
    moving_after = []
    for c, label in zip(rec.annotations.t_ns, rec.annotations.labels):
        k = np.searchsorted(gt_t, c)
        hit = np.nonzero(gt_l[k:] == label)[0] if label != "standing" else []
        if len(hit):
            moving_after.append((gt_t[k + hit[0]] - c) / 1e9)
    assert moving_after
    assert a.lag_s is not None and 0.05 <= a.lag_s <= float(np.median(moving_after))
    # a full rotation: the sign-continuous quaternion passes through w = -1 smoothly
    q = a.matrix(("BaseOrientationW", "BaseOrientationX", "BaseOrientationY", "BaseOrientationZ"))
    assert (np.einsum("ij,ij->i", q[1:], q[:-1]) > 0.9).all()
