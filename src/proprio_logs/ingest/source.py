"""What every recording format gives the rest of ingest: channels, raw messages, decoders.

A `Source` is one opened recording, whatever its format; a format registers how to recognise
and open one in `proprio_logs.ingest.formats`. Raw first, decode second: `raw()` yields
undecoded messages (optionally only some topics, optionally in log-time order) and
`decoder(channel)` returns the callable that turns a message's bytes into an object with
attribute or key access. `batches()` gives the same messages per channel as numpy columns over
the bytes they lie in (an MCAP chunk, or a few thousand bag messages), in file order: what the
columnar decoder reads.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, Self

if TYPE_CHECKING:
    import numpy as np

    from proprio_logs.ingest.batch import RawBatch


@dataclass(frozen=True)
class RawMessage:
    """One undecoded message. Times are int64 ns; ``sequence`` is 0 where a format has none."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes
    schema_name: str
    encoding: str


@dataclass(frozen=True)
class Channel:
    """One topic's channel. ``key`` is unique within a source (files of a split bag differ)."""

    key: Any
    topic: str
    type: str
    encoding: str
    schema_encoding: str = ""
    schema: bytes = b""


RawTuple = tuple[Channel, int, int, int, bytes]
"""(channel, log_time_ns, publish_time_ns, sequence, data)."""


class Source(Protocol):
    """One opened recording: a context manager (``with open_source(path) as src:``) that closes
    its files on exit. Readers subclass it for the defaults below; ``name`` is what messages call
    the recording (its path, or its files), ``format`` its kind (``meta.format``)."""

    name: str
    format: str
    warnings: list[str]

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def channels(self) -> list[Channel]: ...

    def raw(self, topics: set[str] | None = None, *, ordered: bool = True) -> Iterator[RawTuple]: ...

    def batches(self, topics: set[str] | None = None) -> Iterator[RawBatch]: ...

    def decoder(self, channel: Channel) -> Callable[[bytes], Any]: ...

    def message_count(self, topics: set[str]) -> int | None:
        """How many messages ``topics`` hold, where the file's index says so cheaply (else None)."""
        return None

    def index_log_times(self, topics: set[str] | None = None) -> dict[str, list[np.ndarray]] | None:
        """Log times per topic from the file's index alone, nothing decompressed (None: the
        messages must be read for them)."""
        return None

    def file_warnings(self) -> list[str]:
        """What is wrong with the file, as far as reading it has found: repairs, damage, how much
        of a cut file was recovered. Ask after reading: a damaged chunk is found when read."""
        return list(self.warnings)

    def close(self) -> None: ...
