"""An MCAP file's records as they stand, for a copy of it (`proprio_logs.export.mcap_annotate`).

Decoding reads messages through `source`; a copy needs every record (schemas, channels,
attachments, metadata) in file order, untouched. Both are ingest's, the one stage that opens
recordings.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel
from mcap.stream_reader import StreamReader

RECORD_LIMIT = 1 << 31
"""Largest record a copy reads (mcap's default refuses attachments a robot may write)."""


@contextmanager
def mcap_records(path: Path) -> Iterator[Iterator[Any]]:
    """The records of the MCAP file ``path`` in file order (mcap's record types); the reader's
    errors (`mcap.exceptions.McapError`, ``ValueError``, ``EOFError``) come from iterating."""
    with open(path, "rb") as f:
        yield iter(StreamReader(f, record_size_limit=RECORD_LIMIT).records)


def channel_encodings(path: Path, *, exclude: Collection[str] = ()) -> set[str]:
    """Message encodings of the channels of MCAP ``path`` but those on ``exclude`` topics: from
    its summary, else from a pass over its records."""
    with open(path, "rb") as f:
        try:
            summary = make_reader(f).get_summary()
        except (McapError, ValueError, EOFError):
            summary = None
    if summary is not None and summary.channels:
        return {c.message_encoding for c in summary.channels.values() if c.topic not in exclude}
    with mcap_records(path) as records:
        return {r.message_encoding for r in records if isinstance(r, Channel) and r.topic not in exclude}
