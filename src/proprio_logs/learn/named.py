"""A model file a caller named (``-m``, ``evaluate MODEL``): `open_model` whose `ModelError` says
which argument is at fault, so the CLI can name its flag."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from proprio_logs.errors import ModelError, ProprioLogsError

if TYPE_CHECKING:
    from proprio_logs.learn.inference import OnnxModel
    from proprio_logs.profiles import Profile


def open_named_model(path: Path | str, profile: Profile | str | Path | None = None) -> OnnxModel:
    """`proprio_logs.learn.inference.open_model`; its errors name ``param`` ``model`` where the
    file is none or no readable model, else ``profile`` (the one given is not the model's, or the
    model carries none and needs one)."""
    from proprio_logs.learn.inference import open_model

    try:
        return open_model(path, profile)
    except ModelError as e:
        e.param = e.param or ("profile" if _readable(Path(path)) else "model")
        raise


def _readable(path: Path) -> bool:
    from proprio_logs.learn.inference import load_model

    try:
        load_model(path)
    except ProprioLogsError:
        return False
    return True
