"""A copy of an MCAP recording with the activity channels added (see `activity_channels`).

Every record of the input (schemas, channels, messages, attachments, metadata) is copied
unchanged (ids may be renumbered), and the header profile is kept. The added channels use the
input's own encoding, because a ``ros2`` profile promises CDR on every channel and a ``ros1``
profile ROS 1 serialisation: ROS readers (mcap_ros2, mcap_ros1, rosbags) refuse or fail on a
file with one foreign channel. A profile-less input whose channels are all CDR (or all ROS 1)
gets that encoding; any other input (JSON, protobuf, mixed) gets JSON channels. Channels of the
added topics already in the input are replaced, so labelling a labelled copy does not stack
them. The input is read, never modified; the output is written beside the target and renamed.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterator, Sequence
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
from mcap.writer import Writer

from proprio_logs._io import atomic_path, check_output
from proprio_logs.errors import OutputError, RecordingError
from proprio_logs.export.activity_channels import PREDICTED_TOPIC, TOPICS, EncodedChannel, activity_channels
from proprio_logs.ingest.mcap.records import channel_encodings, mcap_records
from proprio_logs.types import Deviation, Predictions

__all__ = ["PREDICTED_TOPIC", "copy_with_predictions", "mcap_encoding"]

_PROFILE_ENCODING = {"ros2": "cdr", "ros1": "ros1"}


def mcap_encoding(profile: str, src: Path) -> str:
    """The message encoding the added channels take in a copy of ``src`` (header ``profile``)."""
    if profile in _PROFILE_ENCODING:
        return _PROFILE_ENCODING[profile]
    found = channel_encodings(src, exclude=TOPICS)
    return found.pop() if found in ({"cdr"}, {"ros1"}) else "json"


def merged(channels: Sequence[EncodedChannel]) -> Iterator[tuple[int, int, bytes]]:
    """``(t_ns, channel index, data)`` of every added message, in time order."""
    tagged = [[(t, k, d) for t, d in ch.messages] for k, ch in enumerate(channels)]
    return heapq.merge(*tagged, key=lambda m: (m[0], m[1]))


def copy_with_predictions(
    src: Path,
    dst: Path,
    predictions: Predictions,
    deviations: Sequence[Deviation] | None = None,
    *,
    force: bool = False,
) -> Path:
    """Copy MCAP ``src`` to ``dst`` with the activity channels of ``predictions`` (and of
    ``deviations``, if given) added, in the input's encoding; returns ``dst``.

    Raises:
        OutputError: ``dst`` is ``src``, exists without ``force``, or its folder is missing;
            ``src`` is no .mcap file.
        RecordingError: ``src`` is not an MCAP file or cannot be read.
    """
    src, dst = Path(src), Path(dst)
    check_output(dst, inputs=[src], force=force)
    if src.is_dir() or src.suffix.lower() != ".mcap":
        raise OutputError(
            f"{src} is not an .mcap file, so it cannot be copied as one; copy a bag with "
            "proprio_logs.export.annotated.write_annotated, or write .parquet or .csv instead."
        )
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    skipped: set[int] = set()
    try:
        with mcap_records(src) as records, atomic_path(dst) as tmp, open(tmp, "wb") as fout:
            writer: Writer | None = None
            added: list[EncodedChannel] = []
            added_ids: list[int] = []
            pending: Iterator[tuple[int, int, bytes]] = iter(())
            nxt: tuple[int, int, bytes] | None = None

            def start(profile: str) -> Writer:
                nonlocal added, added_ids, pending, nxt
                w = Writer(fout)
                w.start(profile=profile, library="proprio-logs")
                added = activity_channels(predictions, deviations, encoding=mcap_encoding(profile, src))
                for ch in added:
                    sid = w.register_schema(ch.schema_name, ch.schema_encoding, ch.schema)
                    added_ids.append(w.register_channel(ch.topic, ch.message_encoding, sid, ch.metadata))
                pending = merged(added)
                nxt = next(pending, None)
                return w

            def flush(until: int | None) -> None:
                nonlocal nxt
                assert writer is not None
                while nxt is not None and (until is None or nxt[0] <= until):
                    writer.add_message(added_ids[nxt[1]], nxt[0], nxt[2], nxt[0])
                    nxt = next(pending, None)

            for rec in records:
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
                    if rec.topic in TOPICS:
                        skipped.add(rec.id)
                        continue
                    channel_ids[rec.id] = writer.register_channel(
                        rec.topic, rec.message_encoding, schema_ids.get(rec.schema_id, 0), dict(rec.metadata)
                    )
                elif isinstance(rec, Message):
                    if rec.channel_id in skipped:
                        continue
                    flush(rec.log_time)
                    writer.add_message(
                        channel_ids[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence
                    )
                elif isinstance(rec, Attachment):
                    writer.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
                elif isinstance(rec, Metadata):
                    writer.add_metadata(rec.name, dict(rec.metadata))
            if writer is None:
                raise RecordingError(f"{src} holds no MCAP records; expected an MCAP recording.")
            flush(None)
            writer.finish()
    except (McapError, KeyError, ValueError, EOFError) as err:
        raise RecordingError(
            f"Cannot copy {src} as MCAP ({type(err).__name__}: {err}); the file is not a complete MCAP "
            "recording. Write .parquet or .csv instead."
        ) from err
    return dst
