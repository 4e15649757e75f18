"""The body and arm models' files: a linear map ``y = x @ W (+ b)`` as a small ONNX graph with its
metadata as JSON under one key. One writer and one opener, so both model kinds fail the same way
on a file that is none (one line, naming the ``--body`` flag)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from proprio_logs._io import atomic_path
from proprio_logs.errors import ModelError, one_line
from proprio_logs.limits import text_problem


def save_linear(
    path: Path, weights: np.ndarray, bias: np.ndarray | None, *, graph: str, doc: str, key: str, metadata: str
) -> Path:
    """One ONNX file (float32) computing ``x @ weights (+ bias)``, ``metadata`` under ``key``."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    n_in, n_out = weights.shape
    nodes = [helper.make_node("MatMul", ["x", "W"], ["xw" if bias is not None else "y"])]
    inits = [numpy_helper.from_array(weights.astype(np.float32), "W")]
    if bias is not None:
        nodes.append(helper.make_node("Add", ["xw", "b"], ["y"]))
        inits.append(numpy_helper.from_array(bias.astype(np.float32), "b"))
    g = helper.make_graph(
        nodes,
        graph,
        [helper.make_tensor_value_info("x", TensorProto.FLOAT, ["steps", n_in])],
        [helper.make_tensor_value_info("y", TensorProto.FLOAT, ["steps", n_out])],
        inits,
    )
    model = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)], producer_name="proprio-logs")
    model.doc_string = doc
    helper.set_model_props(model, {key: metadata})
    onnx.checker.check_model(model)
    with atomic_path(path) as tmp:
        tmp.write_bytes(model.SerializeToString())
    return path


def open_linear(path: Path | str, *, key: str, what: str, hint: str = "") -> tuple[Any, str, str]:
    """``(session, metadata JSON, file name)`` of a file `save_linear` wrote with ``key``;
    `ModelError` (``--body``) for an unreadable file, one that is no ONNX model, or one without
    ``key`` (``what``: "body model", "arm model"; ``hint`` closes that message)."""
    import onnxruntime as ort

    path = Path(path)
    name = path.name
    try:
        blob = path.read_bytes()
    except OSError as err:
        raise ModelError(f"{name}: cannot read the {what} ({err.strerror}).", param="body") from err
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    try:
        session = ort.InferenceSession(blob, opts, providers=["CPUExecutionProvider"])
    except Exception as err:  # onnxruntime raises its own untyped errors for a corrupt file
        raise ModelError(f"{name}: not an ONNX model ({one_line(err)[:120]}).", param="body") from err
    props = session.get_modelmeta().custom_metadata_map
    if key not in props:
        raise ModelError(f"{name}: not {_a(what)} (no {key!r} metadata{hint}).", param="body")
    return session, props[key], name


def metadata_fields(text: str, source: str, *, key: str, what: str, version: int) -> dict[str, Any]:
    """The metadata JSON under ``key`` as a dict, bounded before parsing and of format ``version``;
    `ModelError` otherwise (``what``: "body model", "arm model"). Each kind checks its keys next."""
    problem = text_problem(text, "json")
    if problem is not None:
        raise ModelError(f"{source}: metadata property {key!r} {problem}.")
    try:
        d = json.loads(text)
    except ValueError as err:
        raise ModelError(f"{source}: metadata property {key!r} is not JSON.") from err
    if not isinstance(d, dict) or d.get("format_version") != version:
        raise ModelError(f"{source}: not {_a(what)} of format {version} (retrain it with this version).")
    return d


def _a(what: str) -> str:
    """``what`` with its article: "a body model", "an arm model"."""
    return f"{'an' if what[:1] in 'aeiou' else 'a'} {what}"
