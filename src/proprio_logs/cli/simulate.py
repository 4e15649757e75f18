"""CLI: ``proprio-logs simulate`` -- a physics-based recording of a Pepper-like or Nao-like robot."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from proprio_logs.cli._common import cli_errors, out
from proprio_logs.cli._options import ForceOpt, JsonOpt, emit_json, wrote


class Robot(str, Enum):
    pepper = "pepper"
    nao = "nao"


class Scenario(str, Enum):
    script = "script"
    interference = "interference"
    skipped_command = "skipped-command"
    collision = "collision"
    slick_interference = "slick-interference"
    push = "push"
    arm_motions = "arm-motions"


class Floor(str, Enum):
    grip = "grip"
    slick = "slick"


class Format(str, Enum):
    mcap_ros2 = "mcap-ros2"
    mcap_ros1 = "mcap-ros1"
    mcap_json = "mcap-json"
    mcap_protobuf = "mcap-protobuf"
    bag = "bag"
    rosbag2 = "rosbag2"
    rosbag2_mcap = "rosbag2-mcap"


@cli_errors
def simulate_cmd(
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Recording to write (.mcap, .bag, or a rosbag2 folder).")
    ],
    robot: Annotated[Robot, typer.Option(help="Which robot model.")] = Robot.pepper,
    scenario: Annotated[Scenario, typer.Option(help="What happens in the recording.")] = Scenario.script,
    seed: Annotated[int, typer.Option(help="Random seed: same seed, same recording.")] = 0,
    format: Annotated[Format, typer.Option("--format", help="Recording format.")] = Format.mcap_ros2,
    floor: Annotated[Floor, typer.Option(help="Wheel-floor friction (Pepper): grip or slick.")] = Floor.grip,
    duration: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
    unit: Annotated[
        int, typer.Option(min=0, help="Which simulated robot: recordings of one unit share its sensor biases.")
    ] = 0,
    randomise: Annotated[
        bool,
        typer.Option(
            "--randomise",
            help="Domain randomisation: draw this unit's body and sensors (lean, arm sway, servo gains, IMU mounting, current gain/offset) and this recording's floor traction, latency, noise, drop-outs and jitter; off: today's simulator.",
        ),
    ] = False,
    force: ForceOpt = False,
    as_json: JsonOpt = False,
) -> None:
    """Simulate a recording in MuJoCo: the reference script, interference, a skipped command or a collision.

    --json prints the recording written: robot, scenario, seed, floor, durations, messages per topic,
    events and (with --randomise) the domain drawn."""
    from proprio_logs._io import check_output
    from proprio_logs.sim import simulate
    from proprio_logs.sim.params import Realism

    check_output(output, force=force, folder=format.value.startswith("rosbag2"))
    res = simulate(
        robot.value,
        scenario.value,
        seed,
        output,
        format=format.value,
        duration_s=duration,
        floor=floor.value,
        realism=Realism(unit=unit, randomise=randomise),
    )
    wrote(
        res.path,
        f" ({res.robot}, {res.scenario}, seed {res.seed}, floor {res.floor}): "
        f"{res.duration_s:.1f} s simulated in {res.wall_s:.1f} s",
    )
    from dataclasses import asdict

    domain = asdict(res.domain) if randomise else None
    if as_json:
        return emit_json(
            {
                "output": str(res.path),
                "robot": res.robot,
                "scenario": res.scenario,
                "seed": res.seed,
                "floor": res.floor,
                "duration_s": res.duration_s,
                "wall_s": res.wall_s,
                "messages": dict(sorted(res.counts.items())),
                "events": [[t, w] for t, w in res.events],
                "domain": domain,
            }
        )
    if domain is not None:
        d = {k: (tuple(round(x, 4) for x in v) if isinstance(v, tuple) else round(v, 4)) for k, v in domain.items()}
        out.print("  domain: " + ", ".join(f"{k}={v}" for k, v in d.items()), highlight=False, soft_wrap=True)
    for topic, n in sorted(res.counts.items()):
        out.print(f"  {topic:<24} {n:>7} messages")
    for t, what in res.events:
        if not what.startswith("annotation"):
            out.print(f"  t = {t:7.2f} s  {what}")


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("simulate")(simulate_cmd)
