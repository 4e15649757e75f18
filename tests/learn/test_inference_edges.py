"""A centred model labels the recording's edges from a padded window, flagged ``edge`` (issue 22,
point 3): not ``unknown`` for half a window at each end (15 s of every file at 1 Hz)."""

from __future__ import annotations

import dataclasses

import numpy as np
import polars as pl

from proprio_logs.export.tables import read_predictions, write_predictions
from proprio_logs.learn import data
from proprio_logs.learn.evaluate import evaluate
from proprio_logs.learn.inference import load_model
from proprio_logs.learn.windows import edge_rows
from proprio_logs.types import Predictions


def test_edges_are_labelled_from_the_end_row_repeated(model_files, frames, pepper):
    f = frames[2]
    m = load_model(model_files["tcn"], pepper)
    pred = m.predict(f)
    n = len(f)
    assert pred.edge is not None and np.flatnonzero(pred.edge).tolist() == [*range(15), *range(n - 15, n)]
    assert pred.valid[:15].all() and pred.valid[-15:].all() and np.isfinite(pred.proba[pred.edge]).all()
    # each edge step's probabilities are the model's on its window padded with the end row
    x = f.matrix(pepper.attributes).astype(np.float32)
    padded = np.pad(x, ((15, 15), (0, 0)), mode="edge")
    for t in (0, 7, 14, n - 15, n - 1):
        np.testing.assert_allclose(pred.proba[t], m.predict_windows(padded[None, t : t + 31])[0], atol=1e-6)
    # a sensor gap inside the recording stays unknown: no data is invented there
    gap = np.flatnonzero(~f.valid)
    assert not pred.valid[gap[0] - 15 : gap[-1] + 16].any() and not pred.edge[gap[0] - 15 : gap[-1] + 16].any()
    # the other steps are what they were
    old = m.predict(f, edges=False)
    assert not old.valid[:15].any() and not old.edge.any()
    assert np.array_equal(old.valid, pred.valid & ~pred.edge)
    assert np.array_equal(old.proba[old.valid], pred.proba[old.valid])


def test_a_causal_model_keeps_its_start_unknown(model_files, frames, pepper):
    pred = load_model(model_files["tcn-causal"], pepper).predict(frames[2])
    assert not pred.edge.any() and not pred.valid[:30].any() and pred.valid[30]


def test_edges_start_at_the_first_valid_row(pepper):
    ok = np.ones(60, bool)
    ok[:4] = False  # a sensor that started late
    ok[58:] = False
    steps, idx = edge_rows(ok, 11)
    assert steps.tolist() == [4, 5, 6, 7, 8, 53, 54, 55, 56, 57]
    assert idx[0].tolist() == [4] * 6 + [5, 6, 7, 8, 9] and idx[-1].tolist() == [52, 53, 54, 55, 56] + [57] * 6
    ok[30] = False  # a gap inside: the edges' padded windows still hold only valid rows
    assert edge_rows(ok, 11)[0].tolist() == steps.tolist()
    ok[6] = False  # ... unless the gap is inside them
    assert 4 not in edge_rows(ok, 11)[0].tolist()
    assert len(edge_rows(np.ones(10, bool), 11)[0]) == 0  # shorter than one window: no edges


def test_edge_column_round_trips_and_is_scored_apart(model_files, frames, pepper, tmp_path):
    m = load_model(model_files["tcn"], pepper)
    pred = m.predict(frames[2])
    assert "edge" in pred.to_polars().columns
    back = read_predictions(write_predictions(pred, tmp_path / "p.parquet"))
    assert back.edge is not None and np.array_equal(back.edge, pred.edge)
    ev, _ = evaluate(m, [frames[2]])
    labelled = data.labels(frames[2], pepper.classes) >= 0
    assert ev.edge is not None and ev.edge.n == int((pred.edge & labelled).sum()) == 30
    no_cmd = dataclasses.replace(frames[2], df=frames[2].df.with_columns(pl.lit(None, pl.Utf8).alias("commanded")))
    assert m.predict(no_cmd).edge.sum() == 30  # labelling needs no annotation


def test_edge_labels_raise_no_deviation():
    """diff-control reads a padded window's label at the recording's edges as no evidence: a
    robot recorded mid-move, labelled standing there, is not a deviation (as when it was unknown)."""
    from proprio_logs.analyze.deviations import find_deviations

    n, classes = 100, ("standing", "forward")
    guess = np.ones(n, np.int64)
    guess[:15] = 0  # the first 1.5 s: standing, while forward was commanded
    proba = np.eye(2, dtype=np.float32)[guess]
    t = np.arange(n, dtype=np.int64) * 100_000_000
    edge = np.zeros(n, bool)
    edge[:15] = True
    pred = Predictions(t, classes, proba, np.ones(n, bool), ("forward",) * n, "m", edge=edge)
    assert find_deviations(pred, lag_s=0.2) == [] and pred.valid.all()  # and pred is left as it was
    unflagged = dataclasses.replace(pred, edge=None)
    assert [d.observed for d in find_deviations(unflagged, lag_s=0.2)] == ["standing"]
