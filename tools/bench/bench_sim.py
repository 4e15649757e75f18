"""How fast does the simulator run? A 5-minute Pepper script must take < 30 s on one core.

Simulates the Pepper ``script`` truncated to 300 s (and the Nao script, 240 s), reports wall
and CPU time of the physics loop and of the whole call (streams + writing the MCAP).
CPU time is the fairer figure on a shared machine.

    .venv/bin/python tools/bench/bench_sim.py [--repeat 1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from proprio_logs.sim import simulate
from proprio_logs.sim.pepper_model import TIMESTEP


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    table = Table(title="simulate(): seconds per recording")
    for col in ("robot", "sim s", "physics wall s", "us/step", "total wall s", "total CPU s", "x real time", "MB"):
        table.add_column(col, justify="right")
    with tempfile.TemporaryDirectory() as d:
        for robot, dur in (("pepper", 300.0), ("nao", 240.0)):
            for k in range(args.repeat):
                out = Path(d) / f"{robot}{k}.mcap"
                c0 = time.process_time()
                res = simulate(robot, "script", k, out, duration_s=dur)
                cpu = time.process_time() - c0
                steps = res.duration_s / TIMESTEP
                table.add_row(
                    robot, f"{res.duration_s:.0f}", f"{res.physics_s:.2f}", f"{1e6 * res.physics_s / steps:.1f}",
                    f"{res.wall_s:.2f}", f"{cpu:.2f}", f"{res.duration_s / res.wall_s:.0f}",
                    f"{out.stat().st_size / 1e6:.1f}",
                )
    Console().print(table)


if __name__ == "__main__":
    main()
