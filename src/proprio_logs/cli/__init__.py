"""The ``proprio-logs`` command line: thin commands that parse, call the stages and print.

Each command group lives in its own module with a ``register(app)`` function; the heavy
libraries (rerun, onnxruntime, torch, mujoco, ...: ``LAZY`` in tests/test_layers.py, the one list)
are imported inside the functions that use them, so ``--help`` is fast.
"""

from __future__ import annotations

import os
import signal
import sys

# The commands' matrix products are small (an hour of labels: 36k x 32 by 32 x 32), where
# OpenBLAS's thread pool spends ~10% more CPU for no time saved (measured on `label` of 1 h), so
# BLAS runs on one thread unless the user set it; `train` keeps the library's default. Only
# effective before numpy is imported, i.e. when the console script starts.
if "numpy" not in sys.modules and sys.argv[1:2] != ["train"]:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import typer  # noqa: E402

from proprio_logs import __version__
from proprio_logs.cli import diff_control, evaluate, fuse, info, label, profile, simulate, train, view  # noqa: E402

app = typer.Typer(
    name="proprio-logs",
    help="What a robot's body actually did, from its own recorded sensors.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"proprio-logs {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """What a robot's body actually did, from its own recorded sensors."""


for _module in (info, profile, simulate, fuse, train, evaluate, label, diff_control, view):
    _module.register(app)


def _terminated(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main() -> None:
    """Console-script entry point. SIGTERM (``kill``, a job scheduler) ends a command as Ctrl-C
    does: work stops, what is written stays whole, exit status 130 (`_common.cli_errors`)."""
    signal.signal(signal.SIGTERM, _terminated)
    app()
