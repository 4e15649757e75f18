"""Where a message's selected numeric fields sit in its bytes, learnt from the library decoder.

ROS 1 and CDR serialisations put a field at a byte offset that depends only on the lengths of
the strings and sequences before it, so consecutive messages of one channel (same joint names,
same array lengths) share one byte layout. `derive` finds that layout for one template message
without parsing anything itself: it flips each byte of the template in turn and asks the
library decoder what changed.

- a byte that changes exactly one selected field belongs to that field;
- a byte that makes decoding fail, changes the message's structural key (joint names, array
  lengths) or several fields at once is structure (a length prefix, a name): later messages
  must carry the template's value there;
- a byte that changes nothing selected (other fields, frame id text, padding) is free.

Each field's bytes must form one span of 1, 2, 4 or 8 bytes; its dtype and byte order are the
ones for which a written test value decodes back exactly. A `Layout` then checks a whole batch
of messages with numpy (same size, same structural bytes) and copies the fields of every
conforming message at once; the caller decodes the rest with the library. Results never depend
on which path ran: `take` on the template reproduces the decoder's values bit for bit, or no
layout is returned.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

import numpy as np

Probe = Callable[[bytes], tuple[tuple[object, ...], Hashable]]
"""Decode message bytes with the library and return (selected field values, structural key)."""

_FLIP = bytes(b ^ 0xFF for b in range(256))

_CANDIDATES: dict[int, tuple[str, ...]] = {
    8: ("<f8", ">f8", "<i8", ">i8", "<u8", ">u8"),
    4: ("<f4", ">f4", "<i4", ">i4", "<u4", ">u4"),
    2: ("<i2", ">i2", "<u2", ">u2"),
    1: ("i1", "u1"),
}


def _norm(v: object) -> tuple[str, object]:
    """A field value compared bit for bit (NaN payloads, signed zeros), floats apart from ints."""
    if isinstance(v, (bool, np.bool_)):
        raise TypeError("booleans have no numeric layout")
    if isinstance(v, (float, np.floating)):
        return ("f", struct.pack("<d", float(v)))
    if isinstance(v, (int, np.integer)):
        return ("i", int(v))
    raise TypeError(type(v).__name__)


def _test_values(dtype: np.dtype) -> tuple[int | float, ...]:
    """Values whose every byte matters, so a span that also covers a neighbour's bytes (or misses
    some of its own) does not read them back."""
    bits = 8 * dtype.itemsize
    if dtype.kind == "f":
        return (float(dtype.type(1 / 3)), float(dtype.type(-1234.5678)))
    if dtype.kind == "i":
        return (-(2 ** (bits - 2)) - 3, 2 ** (bits - 2) + 2 ** (bits - 9) + 5)
    return (2 ** (bits - 1) + 2 ** (bits - 9) + 3, 2 ** (bits - 2) + 5)


GAP = 7
"""Free bytes (padding, mostly) between two structural ones that are checked with them: a
stricter check, in fewer and longer contiguous compares."""


def _rows(buf: np.ndarray, start: np.ndarray, width: int) -> np.ndarray:
    """``buf[start[i] : start[i] + width]`` for every i, as an (n, width) copy (row-wise gather
    from a strided view of ``buf``: sliding_window_view's without its per-call checks, which cost
    more than the gather on a chunk's worth of messages)."""
    step = buf.strides[0]
    windows = np.ndarray((len(buf) - width + 1, width), dtype=buf.dtype, buffer=buf, strides=(step, step))
    return windows[start]


@dataclass(frozen=True)
class Layout:
    """One byte layout of a channel's messages: size, structural bytes, field spans.

    ``fixed`` holds contiguous ranges ``(offset, template bytes)`` every conforming message
    repeats; ``runs`` groups consecutive fields that lie back to back with one dtype, so a
    JointState's 20 positions are one copy: ``(offset, count, dtype)`` in field order.
    """

    size: int
    fixed: tuple[tuple[int, np.ndarray], ...]
    runs: tuple[tuple[int, int, str], ...]
    _check: tuple[int, int, np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False, compare=False)
    signature: bytes = field(default=b"", init=False, repr=False, compare=False)
    """Equal for layouts that accept the same messages (same size and structural bytes), e.g.
    two collectors' layouts of one JointState topic: their `conforming` masks are one."""

    def __post_init__(self) -> None:
        parts = [np.int64(self.size).tobytes()]
        for off, want in self.fixed:
            parts += [np.int64(off).tobytes(), np.int64(len(want)).tobytes(), want.tobytes()]
        object.__setattr__(self, "signature", b"".join(parts))
        # The structural bytes as one masked compare: the span from the first to the last fixed
        # byte (widened inside the message to whole 8-byte words), the template's bytes there,
        # and a mask of which bytes must match. One row copy per message instead of one per range.
        if not self.fixed:
            return
        lo = self.fixed[0][0]
        hi = self.fixed[-1][0] + len(self.fixed[-1][1])
        width = -(-(hi - lo) // 8) * 8
        if width <= self.size:
            lo = min(lo, self.size - width)
            hi = lo + width
        tmpl = np.zeros(hi - lo, dtype=np.uint8)
        mask = np.zeros(hi - lo, dtype=np.uint8)
        for off, want in self.fixed:
            tmpl[off - lo : off - lo + len(want)] = want
            mask[off - lo : off - lo + len(want)] = 0xFF
        word = np.uint64 if (hi - lo) % 8 == 0 else np.uint8
        object.__setattr__(self, "_check", (lo, hi - lo, tmpl.view(word), mask.view(word)))

    def conforming(self, buf: np.ndarray, start: np.ndarray, size: np.ndarray) -> np.ndarray:
        """Boolean mask of the messages (data at ``buf[start:start+size]``) with this layout."""
        ok = size == self.size
        idx = np.flatnonzero(ok)
        if self._check is None or not len(idx):
            return ok
        lo, width, tmpl, mask = self._check
        rows = np.ascontiguousarray(_rows(buf, start[idx] + lo, width)).view(tmpl.dtype)
        np.bitwise_xor(rows, tmpl, out=rows)
        np.bitwise_and(rows, mask, out=rows)
        ok[idx[rows.any(axis=1)]] = False
        return ok

    def take(self, buf: np.ndarray, start: np.ndarray) -> list[np.ndarray]:
        """The selected fields of conforming messages: one native-endian column per field."""
        cols: list[np.ndarray] = []
        for off, count, dt in self.runs:
            dtype = np.dtype(dt)
            raw = np.ascontiguousarray(_rows(buf, start + off, count * dtype.itemsize))
            block = raw.view(dtype).astype(dtype.newbyteorder("="), copy=False)
            cols.extend(block[:, k] for k in range(count))
        return cols


def _ranges(mask: np.ndarray, data: bytes) -> tuple[tuple[int, np.ndarray], ...]:
    at = np.flatnonzero(mask)
    if not len(at):
        return ()
    cuts = np.flatnonzero(np.diff(at) > GAP + 1) + 1
    tmpl = np.frombuffer(data, dtype=np.uint8)
    return tuple((int(g[0]), tmpl[g[0] : g[-1] + 1].copy()) for g in np.split(at, cuts))


def derive(data: bytes, probe: Probe, origin: int = 0) -> Layout | None:
    """The layout of ``data`` for the fields ``probe`` returns, or None where none can be had
    (a field that is no fixed-width number, a decoder that reads bytes non-locally, ...).

    Bytes are flipped a block at a time, halving blocks whose outcome is mixed: a block that
    changes nothing is free, one that changes only the structural key is structure, one that
    changes a single field and reads back test values exactly is that field. ``origin`` is
    where the serialisation's alignment starts (4 for CDR, after its encapsulation header), so
    that blocks fall on field boundaries.
    """
    try:
        base_vals, base_key = probe(data)
        base = [_norm(v) for v in base_vals]
    except Exception:  # noqa: BLE001 (the library path will report this message's problem)
        return None
    n = len(data)
    owner = np.full(n, -1, dtype=np.int64)
    fixed = np.zeros(n, dtype=bool)
    found: dict[int, tuple[int, str]] = {}

    def outcome(lo: int, hi: int) -> tuple[bool, frozenset[int]] | None:
        trial = data[:lo] + data[lo:hi].translate(_FLIP) + data[hi:]
        try:
            vals, key = probe(trial)
            return key != base_key, frozenset(j for j, v in enumerate(vals) if _norm(v) != base[j])
        except Exception:  # noqa: BLE001 (a change that breaks decoding is structure)
            return None

    def classify(at: int, width: int) -> None:
        lo, hi = max(at, 0), min(at + width, n)
        if lo >= hi:
            return
        r = outcome(lo, hi)
        if r is not None:
            key_changed, changed = r
            if not changed:
                fixed[lo:hi] = key_changed
                return
            if not key_changed and len(changed) == 1 and hi - lo in _CANDIDATES:
                (j,) = changed
                dt = _dtype_of(data, lo, hi - lo, j, base, base_key, probe)
                if dt is not None and j not in found:
                    found[j] = (lo, dt)
                    owner[lo:hi] = j
                    return
        if hi - lo == 1:
            if r is None or r[0] or len(r[1]) > 1:
                fixed[lo] = True
            else:
                owner[lo] = next(iter(r[1]))
            return
        classify(at, width // 2)
        classify(at + width // 2, width // 2)

    classify(-origin, 1 << max(n + origin, 1).bit_length())
    spans: list[tuple[int, str]] = []
    for j in range(len(base)):
        if j in found:
            spans.append(found[j])
            continue
        pos = np.flatnonzero(owner == j)
        if len(pos) not in _CANDIDATES or pos[-1] - pos[0] + 1 != len(pos):
            return None
        dt = _dtype_of(data, int(pos[0]), len(pos), j, base, base_key, probe)
        if dt is None:
            return None
        spans.append((int(pos[0]), dt))
    layout = Layout(n, _ranges(fixed, data), _runs(spans))
    got = layout.take(np.frombuffer(data, dtype=np.uint8), np.zeros(1, dtype=np.intp))
    if [_norm(c[0].item()) for c in got] != base:
        return None
    return layout


def _dtype_of(
    data: bytes, off: int, width: int, j: int, base: list[tuple[str, object]], key: Hashable, probe: Probe
) -> str | None:
    """The dtype for which test values written at ``off`` decode back as field ``j`` exactly."""
    for dt in _CANDIDATES[width]:
        dtype = np.dtype(dt)
        ok = True
        for value in _test_values(dtype):
            trial = bytearray(data)
            trial[off : off + width] = np.array([value], dtype=dtype).tobytes()
            try:
                vals, k = probe(bytes(trial))
                got = [_norm(v) for v in vals]
            except Exception:  # noqa: BLE001
                ok = False
                break
            want = list(base)
            want[j] = _norm(value if dtype.kind != "f" else float(value))
            if k != key or got != want:
                ok = False
                break
        if ok and all(_changes_only(data, i, j, base, key, probe) for i in (off, off + width - 1)):
            return dt
    return None


def _changes_only(data: bytes, i: int, j: int, base: list[tuple[str, object]], key: Hashable, probe: Probe) -> bool:
    """Flipping byte ``i`` alone changes field ``j`` and nothing else (the span's ends are its own)."""
    trial = bytearray(data)
    trial[i] ^= 0xFF
    try:
        vals, k = probe(bytes(trial))
        got = [_norm(v) for v in vals]
    except Exception:  # noqa: BLE001
        return False
    return k == key and got[j] != base[j] and all(g == b for n, (g, b) in enumerate(zip(got, base)) if n != j)


def _runs(spans: list[tuple[int, str]]) -> tuple[tuple[int, int, str], ...]:
    runs: list[list[int | str]] = []
    for off, dt in spans:
        last = runs[-1] if runs else None
        if last is not None and last[2] == dt and int(last[0]) + int(last[1]) * np.dtype(dt).itemsize == off:
            last[1] = int(last[1]) + 1
        else:
            runs.append([off, 1, dt])
    return tuple((int(o), int(c), str(d)) for o, c, d in runs)
