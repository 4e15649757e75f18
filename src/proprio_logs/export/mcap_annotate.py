"""A copy of an MCAP recording with the predicted activity added as a new channel.

Every record of the input (schemas, channels, messages, attachments, metadata) is copied
unchanged; the predictions go on ``/activity/predicted`` as JSON messages with a JSON-schema
schema (``jsonschema`` encoding), so Foxglove and ``proprio_logs.ingest.read_labels`` show them.
Each message holds the predicted class in ``data`` (what ``read_labels`` reads by default),
``confidence``, ``probabilities`` per class, ``commanded``, ``valid`` and ``t_ns``; log and
publish time are the grid step's time. The input is read, never modified; the output is written
to a temporary file beside it and renamed.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from proprio_logs._io import atomic_path, check_output
from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.types import UNKNOWN, Predictions

PREDICTED_TOPIC = "/activity/predicted"
SCHEMA_NAME = "proprio_logs.PredictedActivity"


def prediction_schema(classes: tuple[str, ...]) -> dict:
    """The JSON schema of one ``/activity/predicted`` message."""
    labels = [*classes, UNKNOWN]
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": SCHEMA_NAME,
        "description": "Activity the body performed at one grid step, as labelled by proprio-logs.",
        "type": "object",
        "properties": {
            "data": {"type": "string", "enum": labels, "description": "predicted activity"},
            "confidence": {"type": ["number", "null"], "description": "probability of the predicted class"},
            "probabilities": {
                "type": "object",
                "properties": {c: {"type": ["number", "null"]} for c in classes},
            },
            "commanded": {"type": ["string", "null"], "description": "commanded activity at this step"},
            "valid": {"type": "boolean", "description": "every sensor had a reading for this step"},
            "t_ns": {"type": "integer", "description": "grid time, nanoseconds"},
            "model": {"type": "string"},
        },
        "required": ["data", "confidence", "valid", "t_ns"],
    }


def _num(x: float) -> float | None:
    return None if math.isnan(x) else round(float(x), 6)


def prediction_messages(pred: Predictions) -> Iterator[tuple[int, bytes]]:
    """``(t_ns, JSON bytes)`` per grid step, in time order."""
    predicted = pred.predicted
    conf = pred.confidence
    commanded = pred.commanded or (None,) * len(pred)
    proba = np.asarray(pred.proba, dtype=np.float64)
    for i, t in enumerate(np.asarray(pred.t_ns, dtype=np.int64).tolist()):
        msg = {
            "data": str(predicted[i]),
            "confidence": _num(conf[i]),
            "probabilities": {c: _num(proba[i, k]) for k, c in enumerate(pred.classes)},
            "commanded": commanded[i],
            "valid": bool(pred.valid[i]),
            "t_ns": t,
            "model": pred.model,
        }
        yield t, json.dumps(msg, separators=(",", ":")).encode()


def copy_with_predictions(
    src: Path,
    dst: Path,
    predictions: Predictions,
    *,
    topic: str = PREDICTED_TOPIC,
    force: bool = False,
) -> Path:
    """Copy MCAP ``src`` to ``dst`` with ``predictions`` on a new JSON channel ``topic``.

    An existing channel of that topic in ``src`` is replaced (its messages are not copied), so
    labelling a labelled copy again does not stack two prediction channels.

    Raises:
        OutputError: ``dst`` is ``src``, exists without ``force``, or its folder is missing.
        RecordingError: ``src`` is not an MCAP file or cannot be read.
    """
    from mcap.exceptions import McapError
    from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import Writer

    src, dst = Path(src), Path(dst)
    check_output(dst, inputs=[src], force=force)
    if src.is_dir() or src.suffix.lower() != ".mcap":
        raise OutputError(
            f"An .mcap output is a copy of an MCAP input, but {src} is not an .mcap file; "
            "write .parquet or .csv instead."
        )
    pending = prediction_messages(predictions)
    nxt = next(pending, None)
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    skipped: set[int] = set()
    try:
        with open(src, "rb") as fin, atomic_path(dst) as tmp, open(tmp, "wb") as fout:
            reader = StreamReader(fin, record_size_limit=1 << 31)
            writer: Writer | None = None
            pred_channel = 0

            def start(profile: str) -> Writer:
                nonlocal pred_channel
                w = Writer(fout)
                w.start(profile=profile, library="proprio-logs")
                sid = w.register_schema(
                    SCHEMA_NAME, "jsonschema", json.dumps(prediction_schema(predictions.classes)).encode()
                )
                pred_channel = w.register_channel(topic, "json", sid, {"generator": "proprio-logs label"})
                return w

            for rec in reader.records:
                if isinstance(rec, Header):
                    writer = start(rec.profile)
                    continue
                if writer is None:
                    writer = start("")
                if isinstance(rec, Schema):
                    if rec.id not in schema_ids:
                        schema_ids[rec.id] = writer.register_schema(rec.name, rec.encoding, rec.data)
                elif isinstance(rec, Channel):
                    if rec.id in channel_ids or rec.id in skipped:
                        continue
                    if rec.topic == topic:
                        skipped.add(rec.id)
                        continue
                    channel_ids[rec.id] = writer.register_channel(
                        rec.topic, rec.message_encoding, schema_ids.get(rec.schema_id, 0), dict(rec.metadata)
                    )
                elif isinstance(rec, Message):
                    if rec.channel_id in skipped:
                        continue
                    while nxt is not None and nxt[0] <= rec.log_time:
                        writer.add_message(pred_channel, nxt[0], nxt[1], nxt[0])
                        nxt = next(pending, None)
                    writer.add_message(channel_ids[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                elif isinstance(rec, Attachment):
                    writer.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
                elif isinstance(rec, Metadata):
                    writer.add_metadata(rec.name, dict(rec.metadata))
            if writer is None:
                raise RecordingError(f"{src} holds no MCAP records; expected an MCAP recording.")
            while nxt is not None:
                writer.add_message(pred_channel, nxt[0], nxt[1], nxt[0])
                nxt = next(pending, None)
            writer.finish()
    except (McapError, KeyError, ValueError, EOFError) as err:
        raise RecordingError(
            f"Cannot copy {src} as MCAP ({type(err).__name__}: {err}); the file is not a complete MCAP "
            "recording. Write .parquet or .csv instead."
        ) from err
    return dst
