"""The CLI's one grammar: options every command spells the same, and the two ways it reports.

``--json`` is a flag: one JSON document on stdout and nothing else there (diagnostics, progress
and "wrote ..." stay on stderr). Files are ``-o/--output PATH``; ``--force`` replaces outputs;
``-m/--model`` is always a model file.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from proprio_logs.api import TimeSource
from proprio_logs.cli._common import notes, safe_text
from proprio_logs.cli._complete import complete_profile

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout instead of the tables.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Replace existing outputs.")]
ModelOpt = Annotated[
    Path | None,
    typer.Option(
        "--model", "-m", metavar="M.onnx", help="Model file (default: the profile's shipped model).", dir_okay=False
    ),
]
ProfileOpt = Annotated[
    str | None,
    typer.Option(
        "--profile",
        "-p",
        metavar="NAME|TOML",
        help="Profile (default: the model's, or the matching shipped one).",
        autocompletion=complete_profile,
    ),
]
MatchedProfileOpt = Annotated[
    str | None,
    typer.Option(
        "--profile",
        "-p",
        metavar="NAME|TOML",
        help="Profile (default: the matching shipped one).",
        autocompletion=complete_profile,
    ),
]
RecordingsArg = Annotated[
    list[Path] | None,
    typer.Argument(
        metavar="REC", help="Recordings (.mcap, .bag, rosbag2 folder), folders of them, or globs.", show_default=False
    ),
]
TimeSourceOpt = Annotated[
    TimeSource | None,
    typer.Option("--time-source", help="Reading times: header stamp (default, else log time), log or publish."),
]


def emit_json(doc: Any) -> None:
    """The command's one JSON document on stdout (NaN and infinities as null: strict JSON)."""
    typer.echo(json.dumps(_finite(doc), indent=2, default=str))


def _finite(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    return x


def one_or_many(docs: list[Any]) -> Any:
    """A command over ``REC...`` reports an object for one recording, a list of them for several."""
    return docs[0] if len(docs) == 1 else docs


def wrote(path: Path | str, detail: str = "") -> None:
    """``wrote PATH`` and ``detail`` (e.g. ``": 3 epochs"``) on stderr, as every command says it."""
    notes.print(f"wrote {safe_text(path)}{detail}", highlight=False, soft_wrap=True)
