"""`evaluate`'s accuracy and `label`'s agreement are one number: annotations that are no class are left out."""

from __future__ import annotations

import dataclasses

import polars as pl

from proprio_logs.analyze.label import summarize
from proprio_logs.learn.evaluate import evaluate
from proprio_logs.learn.inference import load_model


def test_same_number_with_a_real_model_and_frame(model_files, frames):
    f = frames[2]
    cmd = f.df["commanded"].to_list()
    cmd[200:400] = ["wave"] * 200
    f = dataclasses.replace(f, df=f.df.with_columns(pl.Series("commanded", cmd, dtype=pl.Utf8)))
    m = load_model(model_files["tcn"])
    ev, (pred,) = evaluate(m, [f])
    s = summarize(pred, f)
    assert ev.all.accuracy == s.agreement and ev.other_annotations_s == s.other_annotations_s == {"wave": 20.0}
