"""What a model file says about itself: kind, profile, attributes, classes, window, training.

Stored as one JSON string under the ONNX metadata property ``proprio_logs``; no code is ever
executed to read it (no pickle). Torch-free and onnxruntime-free.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

from proprio_logs.errors import ModelError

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


def model_kind(name: str) -> ModelKind:
    """The `ModelKind` called ``name``; `ModelError` listing the known kinds otherwise."""
    try:
        return MODEL_KINDS[name]
    except KeyError:
        raise ModelError(
            f"kind {name!r} is no model kind; expected one of {', '.join(MODEL_KINDS)}.", param="kind"
        ) from None


def check_window(kind: str, window: int) -> None:
    """`ModelError` for a window the ``kind`` cannot span (TCNs: odd, >= 3; the LSTM: >= 2)."""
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
        """Parse and check the JSON; `ModelError` naming the missing or malformed key."""
        try:
            d = json.loads(text)
        except json.JSONDecodeError as err:
            raise ModelError(f"{source}: metadata property {METADATA_KEY!r} is not JSON ({err}).") from err
        if not isinstance(d, dict):
            raise ModelError(f"{source}: metadata property {METADATA_KEY!r} is not a JSON object.")
        version = d.get("format_version")
        if version != FORMAT_VERSION:
            raise ModelError(
                f"{source}: model format version {version!r} is not supported (expected {FORMAT_VERSION}); "
                "retrain it with this proprio-logs version."
            )
        required = ("kind", "profile_name", "profile_hash", "attributes", "classes", "rate_hz", "window", "causal")
        missing = [k for k in required if k not in d]
        if missing:
            raise ModelError(
                f"{source}: model metadata lacks {', '.join(missing)}; it was not written by proprio-logs train."
            )
        try:
            return cls(
                kind=str(d["kind"]),
                profile_name=str(d["profile_name"]),
                profile_hash=str(d["profile_hash"]),
                attributes=tuple(str(a) for a in d["attributes"]),
                classes=tuple(str(c) for c in d["classes"]),
                rate_hz=float(d["rate_hz"]),
                window=int(d["window"]),
                causal=bool(d["causal"]),
                training=dict(d.get("training") or {}),
                metrics=dict(d.get("metrics") or {}),
                profile_toml=str(d.get("profile_toml") or ""),
            )
        except (TypeError, ValueError) as err:
            raise ModelError(f"{source}: malformed model metadata ({err}).") from err

    def with_metrics(self, metrics: dict[str, Any]) -> ModelMetadata:
        return ModelMetadata(
            **{**asdict(self), "attributes": self.attributes, "classes": self.classes, "metrics": metrics}
        )
