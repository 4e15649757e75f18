"""What a model file says about itself: kind, profile, attributes, classes, window, training.

Stored as one JSON string under the ONNX metadata property ``proprio_logs``; no code is ever
executed to read it (no pickle), and every value is checked on reading against the bounds of
`proprio_logs.limits` (a file is input like any other). Torch-free and onnxruntime-free.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from proprio_logs.errors import ModelError
from proprio_logs.limits import (
    MAX_ITEMS,
    MAX_NAME_CHARS,
    MAX_RATE_HZ,
    MAX_WINDOW,
    MAX_WINDOW_VALUES,
    MIN_RATE_HZ,
    in_range,
    short_repr,
    text_problem,
)

METADATA_KEY = "proprio_logs"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class ModelKind:
    """A trainable architecture: its input window (grid steps) and whether it sees the future."""

    name: str
    window: int
    causal: bool
    epochs: int
    description: str
    augment: tuple[float, float] = (0.0, 0.0)
    """Training noise per value and per-window offset, in scaled units (see `train.train`)."""
    cosine: bool = False
    """Cosine learning-rate decay over the epochs (else Adam's constant rate, as in the method)."""


MODEL_KINDS: dict[str, ModelKind] = {
    k.name: k
    for k in (
        ModelKind(
            "lstm-ref", 5, True, 20, "the reference method's network: LSTM(32)-BN-LSTM(32)-BN-Dense, 5 steps up to t"
        ),
        ModelKind(
            "tcn",
            31,
            False,
            30,
            "dilated temporal convolutions over 31 steps centred at t (offline labelling)",
            (0.1, 0.3),
            True,
        ),
        ModelKind(
            "tcn-causal", 31, True, 30, "the same network over the 31 steps up to t (online use)", (0.1, 0.3), True
        ),
    )
}

SEGMENT_KINDS: dict[str, str] = {
    "hausdorff-nn": "the method's nearest neighbour to per-class centroids under the Hausdorff distance",
    "lstm-mixed": "the method's mixed-length LSTM: one network, prefixes zero-padded in front",
    "lstm-per-n": "the method's length-dependent LSTMs: one network per prefix length",
    "gru-prefix": "a causal GRU over the prefix, trained at every step (this project's)",
    "lda-prefix": "a shrinkage linear discriminant per prefix length on the time-aligned readings (this project's)",
}
"""The segment classifiers (`proprio_logs.learn.segments`, which trains them), kept here with
`MODEL_KINDS` so that reading a model's metadata knows every kind there is."""


def model_kind(name: str) -> ModelKind:
    """The `ModelKind` called ``name``; `ModelError` listing the known kinds otherwise."""
    try:
        return MODEL_KINDS[name]
    except KeyError:
        raise ModelError(
            f"kind {name!r} is no model kind; expected one of {', '.join(MODEL_KINDS)}.", param="kind"
        ) from None


def check_window(kind: str, window: int) -> None:
    """`ModelError` for a window the ``kind`` cannot span (TCNs: odd, >= 3; the LSTM: >= 2; any:
    at most `MAX_WINDOW`)."""
    if window > MAX_WINDOW:
        raise ModelError(f"window must be at most {MAX_WINDOW:,} steps, got {window:,}.", param="window")
    if kind == "lstm-ref":
        if window < 2:
            raise ModelError(f"window must be at least 2 steps for lstm-ref, got {window}.", param="window")
    elif window < 3 or window % 2 == 0:
        raise ModelError(
            f"window must be an odd number of steps >= 3 for {kind} (its convolutions span an odd number), got {window}.",
            param="window",
        )


@dataclass(frozen=True)
class ModelMetadata:
    """Everything needed to use a model on a `FusedFrame` and to know where it came from.

    ``attributes`` are the model's input columns in input order; ``window`` rows of them form one
    input; ``causal`` True means rows ``t-window+1 .. t``, False rows ``t-window//2 .. t+window//2``.
    ``training`` holds the recordings, seed, epochs and trim used; ``metrics`` the held-out numbers.
    ``profile_toml`` is the whole profile as TOML (its hash is ``profile_hash``), so the model
    alone is enough to label; "" in models trained before it was stored.
    """

    kind: str
    profile_name: str
    profile_hash: str
    attributes: tuple[str, ...]
    classes: tuple[str, ...]
    rate_hz: float
    window: int
    causal: bool
    training: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, Any] = field(default_factory=dict)
    profile_toml: str = ""
    format_version: int = FORMAT_VERSION

    @property
    def mode(self) -> str:
        """``"causal"`` or ``"centred"`` (the `learn.windows.windows` mode)."""
        return "causal" if self.causal else "centred"

    def to_json(self) -> str:
        d = asdict(self)
        d["mode"] = self.mode
        return json.dumps(d, sort_keys=True)

    @classmethod
    def from_json(cls, text: str, *, source: str = "model") -> ModelMetadata:
        """Parse and check the JSON (its size and nesting before parsing, `limits.text_problem`);
        `ModelError` naming the missing or malformed key, its value (cut short) and the bound."""
        problem = text_problem(text, "json")
        if problem is not None:
            raise ModelError(f"{source}: metadata property {METADATA_KEY!r} {problem}.")
        try:
            d = json.loads(text)
        except ValueError as err:  # JSONDecodeError, or an integer of more than 4300 digits
            raise ModelError(
                f"{source}: metadata property {METADATA_KEY!r} is not JSON ({str(err).split(';')[0]})."
            ) from err
        if not isinstance(d, dict):
            raise ModelError(f"{source}: metadata property {METADATA_KEY!r} is not a JSON object.")
        version = d.get("format_version")
        if version != FORMAT_VERSION:
            raise ModelError(
                f"{source}: model format version {short_repr(version)} is not supported (expected {FORMAT_VERSION}); "
                "retrain it with this proprio-logs version."
            )
        required = ("kind", "profile_name", "profile_hash", "attributes", "classes", "rate_hz", "window", "causal")
        missing = [k for k in required if k not in d]
        if missing:
            raise ModelError(
                f"{source}: model metadata lacks {', '.join(missing)}; it was not written by proprio-logs train."
            )
        _check(d, source)
        return cls(
            kind=d["kind"],
            profile_name=d["profile_name"],
            profile_hash=d["profile_hash"],
            attributes=tuple(d["attributes"]),
            classes=tuple(d["classes"]),
            rate_hz=float(d["rate_hz"]),
            window=d["window"],
            causal=d["causal"],
            training=d.get("training") or {},
            metrics=d.get("metrics") or {},
            profile_toml=d.get("profile_toml") or "",
        )

    def with_metrics(self, metrics: dict[str, Any]) -> ModelMetadata:
        return ModelMetadata(
            **{**asdict(self), "attributes": self.attributes, "classes": self.classes, "metrics": metrics}
        )


def _check(d: Mapping[str, Any], source: str) -> None:
    """`ModelError` for the first value of the parsed metadata ``d`` a model cannot have: a kind
    no proprio-logs trains, a window that kind cannot span, a causality it does not have, a
    non-boolean ``causal``, a grid rate out of bounds, or names that are no bounded lists of
    distinct strings."""

    def bad(key: str, expected: str) -> ModelError:
        return ModelError(f"{source}: model metadata {key!r} must be {expected}, got {short_repr(d.get(key))}.")

    kind = d["kind"]
    if not isinstance(kind, str) or kind not in MODEL_KINDS and kind not in SEGMENT_KINDS:
        raise bad("kind", f"one of {', '.join([*MODEL_KINDS, *SEGMENT_KINDS])}")
    for key in ("profile_name", "profile_hash"):
        if not isinstance(d[key], str) or not 0 < len(d[key]) <= MAX_NAME_CHARS:
            raise bad(key, f"a string of 1 to {MAX_NAME_CHARS} characters")
    for key, least in (("attributes", 1), ("classes", 1)):
        v = d[key]
        ok = isinstance(v, list) and least <= len(v) <= MAX_ITEMS
        if not ok or not all(isinstance(x, str) and 0 < len(x) <= MAX_NAME_CHARS for x in v) or len(set(v)) < len(v):
            raise bad(key, f"a list of {least} to {MAX_ITEMS:,} distinct names of at most {MAX_NAME_CHARS} characters")
    if not isinstance(d["causal"], bool):
        raise bad("causal", "true or false")
    causal = MODEL_KINDS[kind].causal if kind in MODEL_KINDS else True  # a segment model reads a prefix
    if d["causal"] != causal:
        raise bad("causal", f"{str(causal).lower()} for a {kind} model")
    window = d["window"]
    if not isinstance(window, int) or isinstance(window, bool):
        raise bad("window", "a whole number of grid steps")
    if kind in MODEL_KINDS:
        try:
            check_window(kind, window)
        except ModelError as err:
            raise bad("window", str(err).removeprefix("window must be ").split(", got")[0]) from None
    elif not 1 <= window <= MAX_WINDOW:
        raise bad("window", f"from 1 to {MAX_WINDOW:,} readings (the longest prefix)")
    if window * len(d["attributes"]) > MAX_WINDOW_VALUES:
        raise ModelError(
            f"{source}: model metadata 'window' x 'attributes' is {window:,} x {len(d['attributes']):,} values "
            f"per input (at most {MAX_WINDOW_VALUES:,})."
        )
    if not in_range(d["rate_hz"], MIN_RATE_HZ, MAX_RATE_HZ):
        raise bad("rate_hz", f"a grid rate from {MIN_RATE_HZ:g} to {MAX_RATE_HZ:g} Hz")
    for key in ("training", "metrics"):
        if d.get(key) is not None and not isinstance(d[key], dict):
            raise bad(key, "a JSON object")
    if d.get("profile_toml") is not None and not isinstance(d["profile_toml"], str):
        raise bad("profile_toml", "the profile's TOML text")
