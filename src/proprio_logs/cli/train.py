"""CLI: ``proprio-logs train`` (torch): recordings -> one .onnx model. Thin: parse, call
`proprio_logs.learn.train.train`, save, report."""

from __future__ import annotations

import time
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.api import MODEL_KINDS, SEGMENT_KINDS
from proprio_logs.cli._common import QuietOpt, cli_errors, note, plural, warn_for
from proprio_logs.cli._extras import need
from proprio_logs.cli._fleet import FromListOpt
from proprio_logs.cli._frames import load_frames
from proprio_logs.cli._help import table
from proprio_logs.cli._options import ForceOpt, JsonOpt, wrote
from proprio_logs.cli._outputs import check_suffix
from proprio_logs.cli._train_options import (
    TRAIN_OPTIONS_HELP,
    ClassWeights,
    ClassWeightsOpt,
    EpochsOpt,
    HoldoutOpt,
    ModelOutputOpt,
    PatienceOpt,
    Recs,
    SeedOpt,
    SensorsOpt,
    ThreadsOpt,
    TrainProfileOpt,
    TrimOpt,
    ValOpt,
    WindowOpt,
    WindowSOpt,
)
from proprio_logs.cli._train_report import epoch_progress, report_trained

KINDS = {
    **{
        k: m.description for k, m in sorted(MODEL_KINDS.items(), key=lambda kv: (kv[0] != "tcn", kv[0] != "tcn-causal"))
    },
    **{k: f"(segment model) {d}" for k, d in SEGMENT_KINDS.items()},
}
"""Every kind train offers, with its description from the model-kind registry (`learn.metadata`)."""


class Kind(str, Enum):
    """The kinds of `KINDS` (a test checks they are the same)."""

    tcn = "tcn"
    tcn_causal = "tcn-causal"
    lstm_ref = "lstm-ref"
    hausdorff_nn = "hausdorff-nn"
    lstm_mixed = "lstm-mixed"
    lstm_per_n = "lstm-per-n"
    gru_prefix = "gru-prefix"
    lda_prefix = "lda-prefix"


TRAIN_HELP = f"""Train an activity model on recordings (split by file) and write it as one
.onnx file carrying the whole profile, so other commands need only -m (needs
the 'train' extra).

Recordings are files, fused .parquet frames, folders, quoted globs or
--from-list, as for label and evaluate. Without --val, --holdout of the
recordings validate, and training stops after --patience epochs without a
validation gain, keeping the best epoch.

{table("--kind (default tcn):", KINDS.items())}

{TRAIN_OPTIONS_HELP}

A segment model labels each annotated segment as a whole from its first n
readings (label --segments, evaluate --early).

--json prints the model written (kind, window, attributes, epochs, metrics,
per-class validation, per-epoch history)."""


def train_cmd(
    profile: TrainProfileOpt,
    output: ModelOutputOpt,
    recordings: Recs = None,
    kind: Annotated[Kind, typer.Option("--kind", "-k", metavar="KIND", help="The model kind (see above).")] = Kind.tcn,
    sensors: SensorsOpt = None,
    trim: TrimOpt = 0.0,
    val: ValOpt = None,
    seed: SeedOpt = 0,
    epochs: EpochsOpt = None,
    window: WindowOpt = None,
    window_s: WindowSOpt = None,
    holdout: HoldoutOpt = 0.15,
    patience: PatienceOpt = 6,
    class_weights: ClassWeightsOpt = ClassWeights.auto,
    threads: ThreadsOpt = 1,
    from_list: FromListOpt = None,
    force: ForceOpt = False,
    as_json: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Train an activity model on recordings into one .onnx file (its help: `TRAIN_HELP`)."""
    from proprio_logs.api import attributes_of, check_output, check_window, load_profile, model_kind, window_steps
    from proprio_logs.errors import ModelError
    from proprio_logs.fleet import expand_inputs

    need("torch", "train")  # before any input is read: training is torch's
    check_suffix(output, (".onnx",))
    prof = load_profile(profile)
    recordings = expand_inputs(recordings or [], from_list=from_list)
    from proprio_logs.api import is_segment_kind, save_segment_model, train_segments

    if is_segment_kind(kind.value):  # whole-segment models (learn.segments): first n readings -> motion
        check_output(output, inputs=list(recordings), force=force)
        seg = train_segments(
            load_frames(recordings, prof, "fusing"),
            prof,
            kind=kind.value,
            attributes=attributes_of(prof, sensors),
            epochs=epochs,
            seed=seed,
        )
        save_segment_model(seg, output)
        wrote(
            output,
            f": {kind.value} segment model, {plural(len(seg.metadata.classes), 'class', 'classes')}, "
            f"{plural(seg.n_train, 'segment')}, {seg.seconds:.1f} s",
        )
        return
    spec = model_kind(kind.value)
    if window is not None and window_s is not None:
        raise ModelError("--window and --window-s both give the window: pass one.", param="window_s")
    if window is None:
        from proprio_logs.api import default_window_s

        window, said = window_steps(default_window_s(kind.value) if window_s is None else window_s, prof.rate_hz)
        if said:
            note(f"window: {said}")
    check_window(kind.value, window)
    val = expand_inputs(val) if val else []
    check_output(output, inputs=[*recordings, *val], force=force)
    attrs = attributes_of(prof, sensors)
    frames = load_frames(recordings, prof, "fusing", trim_s=trim if trim > 0 else None)
    val_frames = load_frames(val, prof, "fusing validation") if val else []
    for f in frames + val_frames:
        for w in f.warnings:
            warn_for(Path(f.source).name, w)
    from proprio_logs.api import save_model, train

    progress, on_epoch = epoch_progress(epochs or spec.epochs, f"train {kind.value}")
    with progress:
        res = train(
            frames,
            profile=prof,
            kind=kind.value,
            attributes=attrs,
            val_frames=val_frames,
            seed=seed,
            epochs=epochs,
            exclude_near_transition=trim > 0,
            trim_s=trim if trim > 0 else None,
            on_epoch=on_epoch,
            window=window,
            holdout=0.0 if val else holdout,
            patience=patience,
            threads=threads,
            class_weights_mode=class_weights.value,
        )
    t_save = time.perf_counter()
    save_model(res.model, res.metadata, output, res.stats)
    report_trained(
        output,
        res,
        frames,
        prof.classes,
        planned_epochs=epochs or spec.epochs,
        onnx_s=time.perf_counter() - t_save,
        holdout=None if val else holdout,
        as_json=as_json,
    )


def register(app: typer.Typer) -> None:
    """Add ``train``."""
    app.command("train", help=TRAIN_HELP, short_help="Train an activity model into one .onnx file.")(
        cli_errors(train_cmd)
    )
