"""Where the shipped default models lie: ``models/`` of a source checkout, or the wheel's copy
under ``<prefix>/share/proprio-logs/models``."""

from __future__ import annotations

import os
import sysconfig
from pathlib import Path

from proprio_logs.limits import SHIPPED_NAME

VARIANTS = {"default": "{p}.onnx", "causal": "{p}-causal.onnx", "lstm-ref": "{p}-lstm-ref.onnx"}

MODELS_DIR_ENV = "PROPRIO_LOGS_MODELS"


def checkout_models_dir() -> Path:
    """``models/`` beside ``src/`` when running from a source checkout (editable install)."""
    return Path(__file__).resolve().parents[3] / "models"


def installed_models_dir() -> Path:
    """Where a wheel install puts the models (pyproject's ``data-files``)."""
    return Path(sysconfig.get_path("data")) / "share" / "proprio-logs" / "models"


def models_dir() -> Path:
    """``$PROPRIO_LOGS_MODELS`` if set, else the checkout's ``models/``, else the installed copy."""
    env = os.environ.get(MODELS_DIR_ENV)
    if env:
        return Path(env)
    checkout = checkout_models_dir()
    return checkout if checkout.is_dir() else installed_models_dir()


def default_model_path(profile_name: str, variant: str = "default") -> Path | None:
    """The shipped model for ``profile_name``: variants ``default`` (centred TCN), ``causal``, ``lstm-ref``.

    None when no such file exists (e.g. a user profile without a trained model), and for a name
    that is no plain file name (`limits.SHIPPED_NAME`, no ``..``): a profile's name comes from
    its TOML, and ``name = "../../x"`` must not open a model outside the models folder (the
    resolved file is checked to lie in it, against links too).
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    if SHIPPED_NAME.fullmatch(profile_name) is None or ".." in profile_name:
        return None
    folder = models_dir()
    path = folder / VARIANTS[variant].format(p=profile_name)
    if not path.is_file() or path.resolve().parent != folder.resolve():
        return None
    return path
