"""lstm-ref reproduces the Keras layers of the method's listing A.2 (initialisation and regulariser)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from proprio_logs.learn.models import LstmRef  # noqa: E402


def test_lstm_ref_starts_like_keras():
    torch.manual_seed(0)
    net = LstmRef(50, 7)
    for lstm, d in ((net.lstm1, 50), (net.lstm2, 32)):
        b = (lstm.bias_ih_l0 + lstm.bias_hh_l0).detach().numpy()
        np.testing.assert_array_equal(b[32:64], 1.0)  # unit_forget_bias, torch gate order i, f, g, o
        np.testing.assert_array_equal(np.delete(b, np.s_[32:64]), 0.0)
        w = lstm.weight_ih_l0.detach().numpy()  # Keras glorot_uniform over the whole (d, 4*units) kernel
        limit = np.sqrt(6 / (d + 4 * 32))
        assert np.abs(w).max() <= limit and np.abs(w).max() > 0.9 * limit
        u = lstm.weight_hh_l0.detach().numpy()  # orthogonal (4*units, units): orthonormal columns
        np.testing.assert_allclose(u.T @ u, np.eye(32), atol=1e-5)


def test_bias_penalty_is_the_keras_l1l2_of_the_biases():
    net = LstmRef(10, 7)
    # Only the 32 forget-gate biases of each LSTM are non-zero (1.0): 0.05 * (32 + 32) per layer.
    assert float(net.penalty().detach()) == pytest.approx(2 * 0.05 * (32 + 32))
    with torch.no_grad():
        net.lstm1.bias_hh_l0.fill_(0.5)
    b1 = (net.lstm1.bias_ih_l0 + net.lstm1.bias_hh_l0).detach().numpy()
    expected = 0.05 * (np.abs(b1).sum() + (b1**2).sum()) + 0.05 * (32 + 32)
    assert float(net.penalty().detach()) == pytest.approx(expected, rel=1e-6)
