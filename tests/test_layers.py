"""The stages' boundaries, read from the source: data flows one way, imports too.

No module imports a later stage (lazy imports inside functions included), module-level imports
form no circle, and the CLI's modules stay thin (each under 200 lines: commands parse and
delegate; library work lives in the stages).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).parents[1] / "src" / "proprio_logs"
ORDER = ("errors", "profiles", "types", "_io", "_procs", "writers", "ingest", "fusion", "learn", "analyze", "export", "sim", "fleet",
         "api", "cli")


def _modules() -> dict[str, tuple[set[str], set[str]]]:
    """module -> (module-level imports, all imports) of proprio_logs modules."""
    out = {}
    for p in SRC.rglob("*.py"):
        mod = ".".join(("proprio_logs", *p.relative_to(SRC).with_suffix("").parts)).removesuffix(".__init__")
        top: set[str] = set()
        every: set[str] = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("proprio_logs"):
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names if a.name.startswith("proprio_logs")]
            else:
                continue
            every.update(names)
            if node.col_offset == 0:
                top.update(names)
        out[mod] = (top, every)
    return out


def _stage(mod: str) -> str:
    return mod.split(".")[1] if "." in mod else "__init__"


def test_no_stage_imports_a_later_one() -> None:
    rank = {s: i for i, s in enumerate(ORDER)}
    mods = _modules()
    assert {_stage(m) for m in mods} - {"__init__"} <= set(ORDER), "a new top-level module needs a place in ORDER"
    wrong = sorted(
        (m, t) for m, (_, every) in mods.items() for t in every
        if _stage(m) in rank and _stage(t) in rank and rank[_stage(t)] > rank[_stage(m)]
    )
    assert wrong == []


def test_module_level_imports_form_no_circle() -> None:
    mods = _modules()
    graph = {
        m: {t for t in top if t in mods and not m.startswith(t + ".") and t != m}  # a parent package runs first anyway
        for m, (top, _) in mods.items()
    }
    seen: dict[str, int] = {}  # 1: on the path, 2: done
    circles: list[list[str]] = []

    def visit(m: str, path: list[str]) -> None:
        seen[m] = 1
        for t in sorted(graph[m]):
            if seen.get(t) == 1:
                circles.append([*path[path.index(t):], t])
            elif t not in seen:
                visit(t, [*path, t])
        seen[m] = 2

    for m in sorted(graph):
        if m not in seen:
            visit(m, [m])
    assert circles == []


def test_cli_modules_are_thin() -> None:
    long = {p.name: n for p in (SRC / "cli").glob("*.py") if (n := len(p.read_text().splitlines())) > 200}
    assert long == {}
