"""CLI: ``proprio-logs profile init REC`` (a starting profile from a recording's topics)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.cli._common import cli_errors, err
from proprio_logs.cli._options import ForceOpt, JsonOpt, emit_json

profile_app = typer.Typer(help="Robot profiles: what a recording's topics and fields mean.", no_args_is_help=True)


@profile_app.command("init")
@cli_errors
def init_command(
    recording: Annotated[Path, typer.Argument(help="Recording to draft the profile from.")],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Output .toml (default: <recording name>.toml here).")
    ] = None,
    name: Annotated[str | None, typer.Option("--name", help="Profile name (default: the recording's name).")] = None,
    force: ForceOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Write a starting profile: sensors from JointState/Imu/MultiArray topics, ranges as observed.

    --json prints {"output", "name", "sensors", "classes"} of the profile written."""
    from proprio_logs._io import atomic_path, check_output
    from proprio_logs.ingest.profile_draft import draft_profile

    out = output if output is not None else Path(f"{recording.name.split('.')[0] or 'profile'}.toml")
    check_output(out, inputs=[recording], force=force)
    text = draft_profile(recording, name=name)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    err.print(
        f"wrote {out}: check its ranges (observed values) against the robot's limits.", highlight=False, soft_wrap=True
    )
    if as_json:
        import tomllib

        doc = tomllib.loads(text)
        emit_json(
            {
                "output": str(out),
                "name": doc.get("name"),
                "sensors": [x.get("name") for x in doc.get("sensors", [])],
                "classes": doc.get("classes", []),
            }
        )


def register(app: typer.Typer) -> None:
    """Add the ``profile`` command group to app."""
    app.add_typer(profile_app, name="profile")
