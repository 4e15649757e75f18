"""Butterworth design, causal and zero-phase IIR filtering, and a running median, in numpy.

The same operations as scipy.signal (``butter``, ``lfilter``, ``lfilter_zi``, ``sosfiltfilt``) and
scipy.ndimage (``median_filter``), checked against them in tests/fusion/test_filters.py, because
importing scipy.signal alone costs ~1 s, a third of labelling an hour of Pepper. `lfilter` runs
the recursion a block of `BLOCK` readings at a time; a filter it would compute less exactly
(order > 2, a pole beyond `MAX_POLE`) goes to scipy itself, paying its import only then.
How each matches scipy, and the accuracy measured: docs/calibration.md ("fusion/filters.py").
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

BLOCK = 64
"""Readings per block of `lfilter`: large enough that the Python loop over blocks is cheap,
small enough that the block matrices (BLOCK x BLOCK) cost little."""

MAX_POLE = 0.985
"""Largest pole radius `lfilter` computes block by block (a 2nd-order Butterworth at 0.005 of
the rate has 0.978); beyond it, or above order 2, scipy's recursion keeps the accuracy."""


MEDIAN_BLOCK = 1 << 18
"""Window elements per block of `running_median` (2 MB of float64)."""


def butter(
    order: int, cutoff_hz: float, fs: float, btype: Literal["low", "high"] = "low"
) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of a digital Butterworth filter, as ``scipy.signal.butter(order, cutoff_hz, btype, fs=fs)``."""
    if not 0 < cutoff_hz < fs / 2:
        raise ValueError(f"butter: cutoff {cutoff_hz} Hz must be in (0, {fs / 2}) for a {fs} Hz signal")
    m = np.arange(-order + 1, order, 2)
    p = -np.exp(1j * np.pi * m / (2 * order))  # analog prototype poles (scipy's buttap), no zeros
    z = np.zeros(0, dtype=complex)
    k = 1.0
    warped = 4.0 * np.tan(np.pi * (2.0 * cutoff_hz / fs) / 2.0)  # scipy: fs=2 after normalising
    if btype == "low":
        z, p, k = z, warped * p, k * warped**order
    elif btype == "high":
        z, p, k = np.zeros(order, dtype=complex), warped / p, k * float(np.real(1.0 / np.prod(-p)))
    else:
        raise ValueError(f"butter: btype must be 'low' or 'high', got {btype!r}")
    fs2 = 4.0  # the bilinear transform at scipy's normalised fs = 2
    degree = len(p) - len(z)
    z_z = np.append((fs2 + z) / (fs2 - z), -np.ones(degree))
    p_z = (fs2 + p) / (fs2 - p)
    k_z = k * float(np.real(np.prod(fs2 - z) / np.prod(fs2 - p)))
    return k_z * np.real(np.poly(z_z)), np.real(np.poly(p_z))


def lfilter_zi(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The steady state of a unit step (``scipy.signal.lfilter_zi``): scale by the first input."""
    b, a = _normalise(b, a)
    n = len(a) - 1
    companion = np.zeros((n, n))
    companion[0] = -a[1:]
    companion[1:, :-1] = np.eye(n - 1)
    return np.linalg.solve(np.eye(n) - companion.T, b[1:] - a[1:] * b[0])


def lfilter(b: np.ndarray, a: np.ndarray, x: np.ndarray, zi: np.ndarray | None = None) -> np.ndarray:
    """``scipy.signal.lfilter(b, a, x, axis=0, zi=zi)[0]`` for ``x`` float[n] or float[n, d]
    (``zi`` float[order] or float[order, d]; None: zero initial state), block by block."""
    b, a = _normalise(b, a)
    x = np.asarray(x, dtype=np.float64)
    vector = x.ndim == 1
    x2 = x[:, None] if vector else x
    n, d = x2.shape
    order = len(a) - 1
    z = np.zeros((order, d)) if zi is None else np.asarray(zi, dtype=np.float64).reshape(order, -1) * np.ones((1, d))
    if order > 2 or (order and float(np.abs(np.roots(a)).max()) > MAX_POLE):
        from scipy import signal  # the library, where the block form would lose accuracy

        y = signal.lfilter(b, a, x2, axis=0, zi=z)[0]
        return y[:, 0] if vector else y
    if n == 0 or order == 0:
        y = b[0] * x2
        return y[:, 0] if vector else y
    T, S, R, AL = _block_maps(b, a, min(BLOCK, n))
    L = len(T)
    nb = -(-n // L)
    X = np.zeros((nb * L, d))
    X[:n] = x2
    X = X.reshape(nb, L, d)
    W = R @ X  # each block's contribution to the next block's state, (nb, order, d)
    Z = np.empty((nb, order, d))
    for j in range(nb):
        Z[j] = z
        z = AL @ z + W[j]
    y = (T @ X + S @ Z).reshape(nb * L, d)[:n]
    return y[:, 0] if vector else y


def filtfilt(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Zero-phase filtering along axis 0 as ``scipy.signal.sosfiltfilt`` does for one section
    (``b``, ``a`` of order <= 2): odd extension by 3 * (3 - trailing zero coefficients) readings,
    each pass started in the steady state of its first value."""
    b, a = _normalise(b, a)
    x = np.asarray(x, dtype=np.float64)
    b3, a3 = np.zeros(3), np.zeros(3)
    b3[: len(b)], a3[: len(a)] = b, a
    pad = 3 * (3 - min(int(b3[2] == 0), int(a3[2] == 0)))
    if len(x) <= pad:
        raise ValueError(f"filtfilt: the signal needs more than {pad} readings, it has {len(x)}")
    ext = np.concatenate([2 * x[:1] - x[pad:0:-1], x, 2 * x[-1:] - x[-2 : -(pad + 2) : -1]])
    zi = lfilter_zi(b3, a3)
    y = lfilter(b3, a3, ext, np.multiply.outer(zi, ext[0]))
    y = lfilter(b3, a3, y[::-1], np.multiply.outer(zi, y[-1]))[::-1]
    return y[pad:-pad]


def running_median(x: np.ndarray, size: int) -> np.ndarray:
    """``scipy.ndimage.median_filter(x, size, mode="nearest")`` of a 1-D ``x`` (``size`` odd)."""
    if size < 1 or size % 2 == 0:
        raise ValueError(f"running_median: size must be odd and positive, got {size}")
    x = np.asarray(x, dtype=np.float64)
    h = size // 2
    windows = sliding_window_view(np.pad(x, (h, h), mode="edge"), size)
    if np.isnan(x).any():
        return np.median(windows, axis=1)  # NaN where a window holds one, as np.median says
    out = np.empty(len(x))
    step = max(1, MEDIAN_BLOCK // size)
    for i in range(0, len(x), step):  # a few MB at a time: the copy stays in cache, no fresh pages
        block = windows[i : i + step].copy()
        block.partition(h, axis=1)
        out[i : i + step] = block[:, h]
    return out


def _normalise(b: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    b, a = np.atleast_1d(np.asarray(b, dtype=np.float64)), np.atleast_1d(np.asarray(a, dtype=np.float64))
    if a[0] == 0:
        raise ValueError("lfilter: a[0] must not be 0")
    n = max(len(a), len(b))
    b = np.pad(b, (0, n - len(b))) / a[0]
    a = np.pad(a, (0, n - len(a))) / a[0]
    return b, a


def _block_maps(b: np.ndarray, a: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The recursion over L readings as matrices: output = T @ inputs + S @ state, next state =
    AL @ state + R @ inputs (state space of direct form II transposed)."""
    order = len(a) - 1
    A = np.zeros((order, order))
    A[:, 0] = -a[1:]
    A[:-1, 1:] = np.eye(order - 1)
    B = b[1:] - a[1:] * b[0]
    S = np.empty((L, order))  # row i: C A^i, C picks the state's first element
    P = np.empty((L, order))  # row j: A^j B
    S[0], P[0] = np.eye(order)[0], B
    for i in range(1, L):
        S[i] = S[i - 1] @ A
        P[i] = A @ P[i - 1]
    h = np.concatenate([[b[0]], S[:-1] @ B])  # impulse response
    idx = np.arange(L)
    lag = idx[:, None] - idx[None, :]
    T = np.where(lag >= 0, h[np.clip(lag, 0, None)], 0.0)
    R = P[::-1].T  # column k: A^(L-1-k) B
    AL = np.linalg.matrix_power(A, L)
    return T, S, R, AL
