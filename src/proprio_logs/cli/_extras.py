"""Optional extras, checked before any work: a missing one is one line naming the extra and the
``pip install`` that adds it (never "a bug", never after minutes of fusing)."""

from __future__ import annotations

import importlib.util

from proprio_logs.errors import ProprioLogsError

EXTRAS = {"torch": "train", "mujoco": "sim", "matplotlib": "plots", "ray": "fleet"}
"""The optional library -> the extra of ``pyproject.toml`` that installs it."""


class MissingExtraError(ProprioLogsError):
    """An optional library the asked-for work needs is not installed."""


def install_hint(module: str, what: str) -> str:
    extra = EXTRAS[module]
    return f"{what} needs the '{extra}' extra ({module}); install it with: pip install 'proprio-logs[{extra}]'"


def installed(module: str) -> bool:
    """Whether ``module`` can be imported, without importing it."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # ModuleNotFoundError from an import hook; a broken __spec__
        return False


def need(module: str, what: str, param: str | None = None) -> None:
    """`MissingExtraError` if ``module`` (a key of `EXTRAS`) is missing; ``what`` says what
    needs it (``train``, ``--plots``), ``param`` the flag that asked for it."""
    if not installed(module):
        raise MissingExtraError(install_hint(module, what) + ".", param=param)


def missing_extra(e: BaseException) -> str | None:
    """The install line for a `ModuleNotFoundError` of an optional library (a path the checks
    before the work did not foresee); None for any other error."""
    if isinstance(e, ModuleNotFoundError) and e.name:
        top = e.name.split(".")[0]
        if top in EXTRAS:
            return install_hint(top, "this") + "."
    return None
