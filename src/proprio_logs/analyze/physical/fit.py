"""Fitting a `BodyModel` on clean recordings: least squares on numpy, no torch.

Each block of the linear model is fitted on its own rows (`body_model` lists them): the wheel
geometry from the gyro (yaw) and the IMU's acceleration (vx, vy, on the wheels' acceleration, so
no velocity has to be integrated), the command's filter weights per axis against the wheels'
twist (with a per-recording speed gain, as `residuals` applies it), the currents on the wheels'
state. Per-recording sensor biases are removed before each fit (medians at rest), as `residuals`
centres each recording.
"""

from __future__ import annotations

from dataclasses import asdict, replace

import numpy as np

from proprio_logs.analyze.physical.body_model import (
    BodyMetadata,
    BodyModel,
    feature_names,
    features,
    output_names,
)
from proprio_logs.analyze.physical.params import CheckParameters
from proprio_logs.analyze.physical.residuals import noise_features, residuals, speed_gain, trimmed_square
from proprio_logs.analyze.physical.signals import BaseSignals
from proprio_logs.errors import ProprioLogsError
from proprio_logs.profiles import Profile


class BodyFitError(ProprioLogsError):
    """The recordings cannot fit a body model (too few valid steps, no motion)."""


def _ridge(x: np.ndarray, y: np.ndarray, ridge: float) -> np.ndarray:
    """Least squares ``x @ b ~ y`` with a ridge penalty relative to each column's mean square."""
    scale = np.sqrt(np.mean(x**2, axis=0)) + 1e-12
    xs = x / scale
    a = xs.T @ xs + ridge * len(x) * np.eye(x.shape[1])
    return np.linalg.solve(a, xs.T @ y) / scale[:, None] if y.ndim == 2 else np.linalg.solve(a, xs.T @ y) / scale


def _centred(v: np.ndarray, rest: np.ndarray) -> np.ndarray:
    return v - np.median(v[rest] if rest.sum() >= 20 else v, axis=0)


def fit_body_model(
    signals: list[BaseSignals], profile: Profile, params: CheckParameters | None = None, *, training: dict | None = None
) -> BodyModel:
    """A `BodyModel` of ``profile``'s base from clean recordings' `BaseSignals` (thresholds unset:
    `detector.calibrate` sets them on other clean recordings)."""
    params = params or CheckParameters()
    sigs = [s for s in signals if s.valid.sum() >= 50]
    if not sigs:
        raise BodyFitError("no recording has 50 valid steps of wheels, IMU and command to fit a body model on.")
    k = sigs[0].wheels.shape[1]
    currents = all(s.currents is not None for s in sigs)
    names = feature_names(k, params.command_taus_s)
    outs = output_names(k, currents)
    col = {n: i for i, n in enumerate(names)}
    wcols = [col[f"w_{i}"] for i in range(k)]
    dwcols = [col[f"dw_{i}"] for i in range(k)]
    state = [col[f"{w}_{i}"] for w in ("w", "dw", "fric") for i in range(k)] + [col["one"]]
    x_all, acc, gyro, cur = [], [], [], []
    for s in sigs:
        ok = s.valid
        x = features(s, params)[ok]
        rest = (np.abs(np.nan_to_num(s.command[ok])).sum(1) == 0) & (np.abs(x[:, wcols]).max(1) < params.friction_rads)
        x_all.append(x)
        acc.append(_centred(s.accel[ok], rest))
        gyro.append(_centred(s.gyro[ok], rest))
        if currents:
            cur.append(s.currents[ok])  # type: ignore[index]
    x = np.concatenate(x_all)
    w = np.zeros((len(names), len(outs)))
    m_z = _ridge(x[:, wcols], np.concatenate(gyro), params.ridge)
    m_xy = _ridge(x[:, dwcols], np.concatenate(acc), params.ridge)
    geometry = np.vstack([m_xy.T, m_z])  # [3, k]: wheel rad/s -> vx, vy, wz
    for a in range(3):
        w[wcols, 3 + a] = geometry[a]
    for a in range(2):
        w[dwcols, 6 + a] = geometry[a]
    if currents:
        w[np.ix_(np.asarray(state), 8 + np.arange(k))] = _ridge(x[:, state], np.concatenate(cur), params.ridge)
    # The command's filter weights per axis, against the wheels' twist, a per-recording gain
    # applied (twice: the first fit sets the gains the second uses).
    twist = [xi[:, wcols] @ geometry.T for xi in x_all]
    gains = [np.ones(3) for _ in x_all]
    cols = [col[n] for n in names if n.startswith("cmd_")]  # every axis: a rotation's sideways leak too
    for _ in range(2):
        for a in range(3):
            xa = np.concatenate([xi[:, cols] * g[a] for xi, g in zip(x_all, gains)])
            ya = np.concatenate([t[:, a] for t in twist])
            w[cols, a] = _ridge(xa, ya, params.ridge)
        for i, (xi, t) in enumerate(zip(x_all, twist)):
            e = xi @ w[:, :3]
            every = np.ones(len(e), dtype=bool)
            gains[i] = np.array([speed_gain(t[:, a], e[:, a], every) for a in range(3)])
    md = BodyMetadata(profile.name, profile.hash, k, currents, asdict(params), {}, {}, training or {})
    model = BodyModel(w, np.zeros(len(outs)), md)
    # The range of the recordings' own friction (`residuals.friction`): what a clean body may have.
    own = np.array([residuals(model, s).friction for s in sigs]) if currents else np.zeros((0, 3))
    bounds = [[float(own[:, a].min()), float(own[:, a].max())] for a in range(3)] if len(own) else []
    md = replace(md, friction=bounds)
    model = BodyModel(w, np.zeros(len(outs)), md)
    # Each channel's noise floor as a function of the expected motion and its rate of change
    # (`residuals.noise_scale`): least squares of the squared residuals, coefficients kept >= 0.
    rows, sq = [], []
    for s in sigs:
        r = residuals(model, s)
        ok = r.valid
        rows.append(noise_features(r.expected, r.typical, s.rate_hz)[ok])
        sq.append(r.raw[ok] ** 2)
    f, q = np.concatenate(rows), np.concatenate(sq)
    noise = []
    for j in range(q.shape[1]):
        y = q[:, j]
        coef = np.maximum(np.linalg.lstsq(f, y, rcond=None)[0], 0.0)
        if coef[0] <= 0:
            coef[0] = max(float(np.median(y)), 1e-12)
        noise.append([float(np.sqrt(v)) for v in coef])
    # Each channel's reference for the per-recording scale: the trimmed mean square of the
    # residual in model floors on the training recordings (`residuals.residuals`, ``own``).
    model = BodyModel(w, np.zeros(len(outs)), replace(md, noise=[[*row, 1.0] for row in noise]))
    units = []
    for s in sigs:
        r = residuals(model, s, own=False)
        units.append(r.z[r.valid])
    u = np.concatenate(units)
    for j, row in enumerate(noise):
        row.append(trimmed_square(u[:, j]))
    return BodyModel(w, np.zeros(len(outs)), replace(md, noise=noise, friction=bounds))
