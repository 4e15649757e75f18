"""Where the shipped default models lie (``models/`` at the repository root)."""

from __future__ import annotations

import os
from pathlib import Path

VARIANTS = {"default": "{p}.onnx", "causal": "{p}-causal.onnx", "lstm-ref": "{p}-lstm-ref.onnx"}

MODELS_DIR_ENV = "PROPRIO_LOGS_MODELS"


def models_dir() -> Path:
    """``$PROPRIO_LOGS_MODELS`` if set, else ``models/`` of the source checkout."""
    env = os.environ.get(MODELS_DIR_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "models"


def default_model_path(profile_name: str, variant: str = "default") -> Path | None:
    """The shipped model for ``profile_name``: variants ``default`` (centred TCN), ``causal``, ``lstm-ref``.

    None when no such file exists (e.g. a user profile without a trained model).
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    path = models_dir() / VARIANTS[variant].format(p=profile_name)
    return path if path.is_file() else None
