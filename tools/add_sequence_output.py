#!/usr/bin/env python3
"""Give TCN models exported before ``proba_seq`` existed that output, weights untouched.

A TCN's graph ends ``... Relu -> Gather(axis 2, index -1) -> Gemm(fc) -> Softmax``: the last
step of an unpadded convolution stack. With the time axis made dynamic, the same stack over R
rows yields R - W + 1 steps; ``Transpose -> MatMul(fc weight^T) -> Add(bias) -> Softmax`` over
them is every window's probabilities in one pass (what `learn.features.WithFeatures` exports for
new models, beside their penultimate features). The file is rewritten only when onnxruntime gives the same ``proba`` as before and
``proba_seq`` equals ``proba`` window by window on random rows (to 1e-4: float32 convolutions
over a longer input sum in another order) with the same class wherever the top two differ by
more than 1e-3.

    .venv/bin/python tools/add_sequence_output.py models/nao.onnx models/nao-causal.onnx [--check-only]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import onnx
from onnx import helper

from proprio_logs._io import atomic_path
from proprio_logs.learn.inference import model_from_bytes

SEQ = "proba_seq"


def add_sequence_output(proto: onnx.ModelProto) -> onnx.ModelProto | None:
    """A copy of ``proto`` with ``proba_seq``, or None when the graph is not a plain exported TCN."""
    g = proto.graph
    if any(o.name == SEQ for o in g.output):
        return None
    ops = [n.op_type for n in g.node]
    if "Conv" not in ops or ops[-3:] != ["Gather", "Gemm", "Softmax"]:
        return None
    gather, gemm = g.node[-3], g.node[-2]
    attrs = {a.name: helper.get_attribute_value(a) for a in gemm.attribute}
    if attrs.get("transB") != 1 or attrs.get("alpha", 1.0) != 1.0 or attrs.get("beta", 1.0) != 1.0:
        return None
    out = onnx.ModelProto()
    out.CopyFrom(proto)
    g = out.graph
    g.input[0].type.tensor_type.shape.dim[1].ClearField("dim_value")
    g.input[0].type.tensor_type.shape.dim[1].dim_param = "rows"
    feats, weight, bias = gather.input[0], gemm.input[1], gemm.input[2]
    g.node.extend([
        helper.make_node("Transpose", [feats], ["seq/steps"], perm=[0, 2, 1], name="seq/Transpose"),
        helper.make_node("Transpose", [weight], ["seq/weight_t"], perm=[1, 0], name="seq/WeightT"),
        helper.make_node("MatMul", ["seq/steps", "seq/weight_t"], ["seq/logits"], name="seq/MatMul"),
        helper.make_node("Add", ["seq/logits", bias], ["seq/biased"], name="seq/Add"),
        helper.make_node("Softmax", ["seq/biased"], [SEQ], axis=-1, name="seq/Softmax"),
    ])
    n_classes = g.output[0].type.tensor_type.shape.dim[1].dim_value
    g.output.append(helper.make_tensor_value_info(SEQ, onnx.TensorProto.FLOAT, ["batch", "steps", n_classes]))
    onnx.checker.check_model(out)
    return out


def check(before: bytes, after: bytes, name: str) -> str | None:
    """None when ``after`` agrees with ``before`` (see the module doc), else what differs."""
    old, new = model_from_bytes(before, name), model_from_bytes(after, name)
    if not new._sequence or old.metadata != new.metadata:
        return "the rewritten model has no proba_seq or other metadata"
    w, d = new.metadata.window, len(new.metadata.attributes)
    x = np.random.default_rng(0).normal(size=(300 + w - 1, d)).astype(np.float32) * 0.5
    windows = np.lib.stride_tricks.sliding_window_view(x, w, axis=0).transpose(0, 2, 1)
    p_old = old.predict_windows(np.ascontiguousarray(windows))
    if not np.allclose(new.predict_windows(np.ascontiguousarray(windows)), p_old, rtol=0, atol=1e-6):
        return "proba changed"
    p_seq = new._sequence_pass(x, ["proba_seq"])[0]
    if not np.allclose(p_seq, p_old, rtol=0, atol=1e-4):  # float32 convolutions summed in another order
        return "proba_seq differs from proba"
    top2 = np.sort(p_old, axis=1)[:, -2:]
    clear = top2[:, 1] - top2[:, 0] > 1e-3
    if not np.array_equal(p_seq[clear].argmax(axis=1), p_old[clear].argmax(axis=1)):
        return "proba_seq picks other classes than proba"
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="+", type=Path)
    ap.add_argument("--check-only", action="store_true", help="report, do not rewrite")
    args = ap.parse_args(argv)
    status = 0
    for path in args.models:
        before = path.read_bytes()
        proto = add_sequence_output(onnx.load_from_string(before))
        if proto is None:
            print(f"{path}: left as it is (has proba_seq already, or is not a plain TCN graph)")
            continue
        after = proto.SerializeToString()
        problem = check(before, after, path.name)
        if problem:
            print(f"{path}: NOT rewritten: {problem}")
            status = 1
        elif args.check_only:
            print(f"{path}: would gain proba_seq (checked)")
        else:
            with atomic_path(path) as tmp:
                tmp.write_bytes(after)
            print(f"{path}: proba_seq added (weights and metadata unchanged; checked)")
    return status


if __name__ == "__main__":
    sys.exit(main())
