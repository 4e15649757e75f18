"""CLI: ``proprio-logs profile init REC...`` (a starting profile from recordings' topics)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.api import (
    ACTIVITY_TOPICS,
    MAX_RATE_HZ,
    MIN_RATE_HZ,
    TRUTH_ACTIVITY_TOPIC,
    TRUTH_TWIST_TOPIC,
    atomic_path,
    check_output,
    draft_profile,
)
from proprio_logs.cli._common import QuietOpt, cli_errors, note, out
from proprio_logs.cli._fleet import FromListOpt
from proprio_logs.cli._options import ForceOpt, JsonOpt, emit_json
from proprio_logs.cli._outputs import check_suffix
from proprio_logs.fleet import expand_inputs

profile_app = typer.Typer(
    help="Robot profiles: what a recording's topics and fields mean.", no_args_is_help=True, rich_markup_mode=None
)

OWN_OUTPUT = "written by `proprio-logs label` (a model's own output: a model must not learn from its predictions)"
GROUND_TRUTH = "the simulator's ground truth (`proprio-logs simulate`), which a real robot does not record"


def own_channels() -> dict[str, str]:
    """The toolkit's own output channels, never sensors: topic -> why."""
    return dict.fromkeys(ACTIVITY_TOPICS, OWN_OUTPUT) | dict.fromkeys(
        (TRUTH_ACTIVITY_TOPIC, TRUTH_TWIST_TOPIC), GROUND_TRUTH
    )


@profile_app.command("init", short_help="Draft a profile for your robot from recordings.")
@cli_errors
def init_command(
    recordings: Annotated[
        list[Path] | None,
        typer.Argument(metavar="REC", help="Recordings, folders or globs to draft from.", show_default=False),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", metavar="OUT.toml", help="Profile to write (default: <first name>.toml)."),
    ] = None,
    name: Annotated[
        str | None, typer.Option("--name", metavar="NAME", help="Profile name (default: the first recording's).")
    ] = None,
    annotation: Annotated[
        str | None,
        typer.Option("--annotation", metavar="TOPIC", help="The String topic of activity labels (see above)."),
    ] = None,
    rate: Annotated[
        float | None,
        typer.Option(
            "--rate", metavar="HZ", min=MIN_RATE_HZ, max=MAX_RATE_HZ, help="Grid rate (default: the slowest sensor's)."
        ),
    ] = None,
    from_list: FromListOpt = None,
    force: ForceOpt = False,
    as_json: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Write a starting profile that trains unedited: a sensor of every topic with readings, the
    annotation's labels as classes, a grid rate from the data; per topic what it became and why.

    Classes, ranges and rates are drawn over all the recordings given; the annotation topic is
    found by its name unless --annotation names it. Every key: docs/profiles.md.

    --json prints {"output", "name", "rate_hz", "rate_rule", "classes", "sensors", "annotation",
    "topics": [{"topic", "type", "rate_hz", "what", "sensors"}], "notes"}."""
    paths = expand_inputs(recordings or [], from_list=from_list)
    stem = (recordings[0] if recordings else paths[0]).name.split(".")[0] or "profile"
    dest = output if output is not None else Path(f"{stem}.toml")
    check_output(check_suffix(dest, (".toml",)), inputs=paths, force=force)
    d = draft_profile(paths, name=name or stem, annotation=annotation, rate_hz=rate, exclude=own_channels())
    with atomic_path(dest) as tmp:
        tmp.write_text(d.text, encoding="utf-8")
    if as_json:
        emit_json(
            {
                "output": str(dest),
                "name": d.data["name"],
                "rate_hz": d.data["rate_hz"],
                "rate_rule": d.rate_rule,
                "classes": d.data["classes"],
                "sensors": [s["name"] for s in d.data["sensors"]],
                "annotation": d.data.get("annotation", {}).get("topic"),
                "topics": [
                    {"topic": c.topic, "type": c.type, "rate_hz": c.rate_hz, "what": c.what, "sensors": list(c.sensors)}
                    for c in d.topics
                ],
                "notes": list(d.notes),
            }
        )
    else:
        for c in d.topics:
            out.print(c.line(), highlight=False, soft_wrap=True, markup=False)
        for line in (d.rate_rule, *d.notes):
            out.print(line, highlight=False, soft_wrap=True, markup=False)
    note(f"wrote {dest}: check its ranges (observed values) against the robot's limits.")


def register(app: typer.Typer) -> None:
    """Add the ``profile`` command group to app."""
    app.add_typer(profile_app, name="profile", short_help="Robot profiles: draft one for your robot (profile init).")
