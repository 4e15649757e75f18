"""A batch of one channel's undecoded messages, as numpy columns over the bytes they lie in.

Sources yield batches (an MCAP chunk's messages of one channel, or a few thousand bag
messages joined into one buffer) so that the columnar decoder can look at many messages at
once and nothing holds more than a chunk's worth of bytes.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from proprio_logs.ingest.source import Channel, RawTuple

BAG_BATCH = 4096
"""Messages per batch where a format has no chunks of its own to follow (bags)."""


@dataclass(frozen=True)
class RawBatch:
    """``n`` messages of ``channel`` in file order: times int64 ns, data at ``buf[start:start+size]``."""

    channel: Channel
    log_ns: np.ndarray
    pub_ns: np.ndarray
    buf: np.ndarray
    start: np.ndarray
    size: np.ndarray

    def __len__(self) -> int:
        return len(self.log_ns)

    def data(self, i: int) -> bytes:
        s = int(self.start[i])
        return self.buf[s : s + int(self.size[i])].tobytes()


def batch_of(channel: Channel, log_ns: list[int], pub_ns: list[int], data: list[bytes]) -> RawBatch:
    """One batch from per-message parts (joined once into a single buffer)."""
    size = np.fromiter((len(d) for d in data), dtype=np.int64, count=len(data))
    start = np.zeros(len(data), dtype=np.int64)
    np.cumsum(size[:-1], out=start[1:])
    return RawBatch(
        channel,
        np.asarray(log_ns, dtype=np.int64),
        np.asarray(pub_ns, dtype=np.int64),
        np.frombuffer(b"".join(data), dtype=np.uint8),
        start,
        size,
    )


def batches_from_raw(raw: Iterable[RawTuple], limit: int = BAG_BATCH) -> Iterator[RawBatch]:
    """Group ``raw()`` tuples into per-channel batches of up to ``limit`` messages, in order
    per channel (a batch is yielded when full, the rest at the end)."""
    pending: dict[object, tuple[Channel, list[int], list[int], list[bytes]]] = {}
    for ch, log_ns, pub_ns, _seq, data in raw:
        p = pending.get(ch.key)
        if p is None:
            p = pending[ch.key] = (ch, [], [], [])
        p[1].append(log_ns)
        p[2].append(pub_ns)
        p[3].append(data)
        if len(p[3]) >= limit:
            del pending[ch.key]
            yield batch_of(*p)
    for p in pending.values():
        yield batch_of(*p)
