"""The raw message API: every message of a recording, undecoded, in log-time order."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path

from proprio_logs.ingest.formats import open_source
from proprio_logs.ingest.source import RawMessage


def messages(path: Path | str, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """Yield the recording's messages (``topics`` only, if given) sorted by log time.

    Ties keep file order. Times are int64 ns; ``sequence`` and ``publish_time_ns`` are 0 and
    the log time for formats that have none (rosbags). A truncated MCAP yields what could be
    recovered (see `proprio_logs.ingest.inspect` for the warning).
    """
    src = open_source(path)
    try:
        wanted = set(topics) if topics is not None else None
        for ch, log_t, pub_t, seq, data in src.raw(wanted, ordered=True):
            yield RawMessage(ch.topic, log_t, pub_t, seq, data, ch.type, ch.encoding)
    finally:
        src.close()
