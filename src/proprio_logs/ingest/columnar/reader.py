"""One collector's rows from batches of one channel: copied by layout, or decoded by the library.

For every batch, messages that match a known `Layout` (see `layout.py`) have their fields and
header stamps copied at once; the first message of a new layout is decoded by the library,
its layout learnt, and the rest of the batch tried again. Whatever conforms to no layout is
decoded message by message and goes through the collector's own ``row``, exactly as with the
fast path switched off, so arrays never depend on which path ran. A channel whose messages
keep changing layout (names reordered per message, say) stops learning after a few misses.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from proprio_logs.errors import RecordingError
from proprio_logs.ingest.batch import RawBatch
from proprio_logs.ingest.columnar.layout import Layout, derive
from proprio_logs.ingest.fields import get, stamp_ns

FAST_ENCODINGS = frozenset({"cdr", "ros1"})
"""Serialisations with fixed-width numbers at layout-determined offsets."""

MIN_GROUP = 4
"""Fewer non-conforming messages than this in a batch are decoded one by one."""

MAX_MISSES = 4
"""Learnt layouts that matched fewer than `MIN_GROUP` messages before a channel stops learning."""


@dataclass(frozen=True)
class Plan:
    """What a collector reads from messages like a template: field getters (in the order
    ``build`` takes their columns), a structural key the layout must keep, and ``build``."""

    getters: tuple[Callable[[Any], Any], ...]
    key: Callable[[Any], Any]
    build: Callable[[list[np.ndarray]], np.ndarray]


def _stamp_getters(msg: Any) -> tuple[Callable[[Any], Any], ...]:
    """``header.stamp`` seconds and nanoseconds (ROS 2 or ROS 1 names), or () without a header."""
    try:
        stamp = get(get(msg, "header"), "stamp")
    except AttributeError:
        return ()
    for s, ns in (("sec", "nanosec"), ("secs", "nsecs")):
        if hasattr(stamp, s) and hasattr(stamp, ns):
            return (lambda m, s=s: getattr(m.header.stamp, s), lambda m, ns=ns: getattr(m.header.stamp, ns))
    return ()


class MessageDecoder:
    """One channel's library decoder; a message it cannot decode is a `RecordingError` naming it."""

    def __init__(self, raw: Callable[[bytes], Any], source: str) -> None:
        self.raw = raw
        self.source = source

    def __call__(self, i: int, batch: RawBatch) -> Any:
        try:
            return self.raw(batch.data(i))
        except Exception as err:  # noqa: BLE001 (any decoder failure on bad bytes is bad input)
            ch = batch.channel
            raise RecordingError(
                f"{self.source} is corrupt or mislabelled: a message on {ch.topic} (log time "
                f"{int(batch.log_ns[i])} ns) cannot be decoded as {ch.type or 'its schema'} "
                f"({type(err).__name__}: {err})."
            ) from err


class ChannelReader:
    """Turns batches of one channel into (stamps, has-header mask, rows) for one collector."""

    def __init__(self, collector: Any, decode: MessageDecoder, *, fast: bool) -> None:
        self.collector = collector
        self.decode = decode
        self.fast = fast
        self.layouts: list[tuple[Layout, Plan, int]] = []  # (layout, plan, number of stamp columns)
        self.misses = 0
        self.copied = 0

    def read(
        self, batch: RawBatch, decoded: dict[int, Any], masks: dict[bytes, np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``decoded`` (messages the library decoded) and ``masks`` (`Layout.conforming` over the
        whole batch, by `Layout.signature`) are shared by the readers of one batch, so neither
        decoding nor the structural check runs twice for two collectors of one topic."""
        masks = {} if masks is None else masks
        n = len(batch)
        rows = np.empty((n, len(self.collector.fields)), dtype=np.float64)
        stamp = batch.log_ns.copy()
        header = np.zeros(n, dtype=bool)
        todo = np.ones(n, dtype=bool)
        if self.fast and batch.channel.encoding in FAST_ENCODINGS:
            for entry in self.layouts:
                self._apply(entry, batch, todo, rows, stamp, header, masks)
            while self.misses < MAX_MISSES and np.count_nonzero(todo) >= MIN_GROUP:
                i = int(np.argmax(todo))
                learnt = self._learn(batch, i, decoded)
                if learnt is None:
                    self.misses += 1
                    break
                self.layouts.append(learnt)
                if self._apply(learnt, batch, todo, rows, stamp, header, masks) < MIN_GROUP:
                    self.misses += 1
        for i in np.flatnonzero(todo).tolist():
            msg = decoded.get(i)
            if msg is None:
                msg = decoded[i] = self.decode(int(i), batch)
            rows[i] = self.collector.row(msg)
            s = stamp_ns(msg)
            if s is not None:
                stamp[i] = s
                header[i] = True
        return stamp, header, rows

    def _learn(self, batch: RawBatch, i: int, decoded: dict[int, Any]) -> tuple[Layout, Plan, int] | None:
        msg = decoded.get(i)
        if msg is None:
            msg = decoded[i] = self.decode(i, batch)
        plan = self.collector.plan(msg)
        if plan is None:
            return None
        stamps = _stamp_getters(msg)
        getters = plan.getters + stamps
        raw = self.decode.raw

        def probe(data: bytes) -> tuple[tuple[object, ...], Any]:
            m = raw(data)
            return tuple(g(m) for g in getters), plan.key(m)

        logging.disable(logging.ERROR)  # decoders log what flipped bytes do to strings (mcap_ros1)
        try:
            layout = derive(batch.data(i), probe, origin=4 if batch.channel.encoding == "cdr" else 0)
        finally:
            logging.disable(logging.NOTSET)
        return None if layout is None else (layout, plan, len(stamps))

    def _apply(
        self,
        entry: tuple[Layout, Plan, int],
        batch: RawBatch,
        todo: np.ndarray,
        rows: np.ndarray,
        stamp: np.ndarray,
        header: np.ndarray,
        masks: dict[bytes, np.ndarray],
    ) -> int:
        layout, plan, nstamp = entry
        idx = np.flatnonzero(todo)
        if not len(idx):
            return 0
        sig = layout.signature
        full = masks.get(sig)
        if full is None:
            full = masks[sig] = layout.conforming(batch.buf, batch.start, batch.size)
        hit = idx[full[idx]]
        if not len(hit):
            return 0
        cols = layout.take(batch.buf, batch.start[hit])
        nval = len(cols) - nstamp
        rows[hit] = plan.build(cols[:nval])
        if nstamp:
            stamp[hit] = cols[nval].astype(np.int64) * 1_000_000_000 + cols[nval + 1].astype(np.int64)
            header[hit] = True
        todo[hit] = False
        self.copied += len(hit)
        return len(hit)
