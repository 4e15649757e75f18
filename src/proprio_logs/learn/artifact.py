"""Writing a trained model as one self-contained ``.onnx`` file (torch + onnx; training side).

The graph takes raw fused windows ``x: float32[N, W, d]`` and returns ``proba: float32[N, C]``;
the scaler is folded in, and `ModelMetadata` is stored as JSON in the metadata properties. A kind
with a sequence export (`kinds.ModelKind.sequence`: the TCNs) also takes ``x: float32[N, R, d]`` with R >= W rows and returns ``proba_seq: float32[N, R - W + 1,
C]``, every window's probabilities from one pass, and ``features_seq: float32[N, R - W + 1, F]``,
every window's penultimate features (`features.WithFeatures`; inference uses both).
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from proprio_logs._io import atomic_path
from proprio_logs.learn.kinds import MODEL_KINDS
from proprio_logs.learn.metadata import METADATA_KEY, ModelMetadata
from proprio_logs.learn.ood import STATS_KEY, TrainingStats

if TYPE_CHECKING:
    from torch import nn

INPUT = "x"
OUTPUT = "proba"
OUTPUT_SEQ = "proba_seq"
OUTPUT_FEATURES = "features_seq"
OPSET = 17


def to_onnx_bytes(
    model: nn.Module,
    metadata: ModelMetadata,
    stats: TrainingStats | None = None,
    *,
    input_axes: dict[int, str] | None = None,
    what: str = "model",
) -> bytes:
    """Export ``model`` (`models.Exported`, eval mode) with batch 1 and a dynamic batch axis (or
    ``input_axes``: a segment model's readings axis too); ``stats`` (`ood.TrainingStats`) go
    under their own metadata property when given. ``what`` names the model in its doc string.

    The legacy exporter (``dynamo=False``) handles the LSTM; exported with batch 1 because the
    exporter warns that LSTMs traced at other batch sizes can misbehave.
    """
    import onnx
    import torch

    from proprio_logs.learn.features import WithFeatures
    from proprio_logs.learn.models import Exported

    model.eval()
    outputs, out_axes = [OUTPUT], {OUTPUT: {0: "batch"}}
    kind = MODEL_KINDS[metadata.kind] if metadata.kind in MODEL_KINDS else None
    if input_axes is None and kind is not None and kind.sequence and isinstance(model, Exported):
        model = WithFeatures(model).eval()
        input_axes = {0: "batch", 1: "rows"}
        outputs += [OUTPUT_SEQ, OUTPUT_FEATURES]
        out_axes |= {OUTPUT_SEQ: {0: "batch", 1: "steps"}, OUTPUT_FEATURES: {0: "batch", 1: "steps"}}
    dummy = torch.zeros(1, metadata.window, len(metadata.attributes), dtype=torch.float32)
    buf = io.BytesIO()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            model,
            (dummy,),
            buf,  # type: ignore[arg-type]  # a file object works (torch's own tests use BytesIO)
            dynamo=False,
            opset_version=OPSET,
            input_names=[INPUT],
            output_names=outputs,
            dynamic_axes={INPUT: input_axes or {0: "batch"}, **out_axes},
        )
    proto = onnx.load_from_string(buf.getvalue())
    del proto.metadata_props[:]
    entry = proto.metadata_props.add()
    entry.key = METADATA_KEY
    entry.value = metadata.to_json()
    if stats is not None:
        extra = proto.metadata_props.add()
        extra.key = STATS_KEY
        extra.value = stats.to_json()
    proto.producer_name = "proprio-logs"
    proto.doc_string = f"proprio-logs {metadata.kind} {what} for profile {metadata.profile_name}"
    onnx.checker.check_model(proto)
    return proto.SerializeToString()


def save_model(model: nn.Module, metadata: ModelMetadata, path: Path, stats: TrainingStats | None = None) -> Path:
    """Write the ``.onnx`` file atomically (temp beside ``path``, then rename)."""
    blob = to_onnx_bytes(model, metadata, stats)
    with atomic_path(Path(path)) as tmp:
        tmp.write_bytes(blob)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # a model is for sharing, not a private temp file
    return Path(path)


def torch_proba(model: nn.Module, x: np.ndarray) -> np.ndarray:
    """float32[N, C] probabilities from the torch model (for the torch-vs-onnxruntime check)."""
    import torch

    model.eval()
    with torch.no_grad():
        return model(torch.from_numpy(np.asarray(x, np.float32))).numpy()
