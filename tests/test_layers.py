"""The stages' boundaries, read from the source: data flows one way, imports too.

No module imports a later stage (lazy imports inside functions included), imports form no
circle (type-checking-only ones aside), and the CLI's modules stay thin (each under 200 lines: commands parse and
delegate; library work lives in the stages).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).parents[1] / "src" / "proprio_logs"
ORDER = ("errors", "limits", "profiles", "types", "_io", "_procs", "writers", "ingest", "fusion", "learn", "analyze", "export", "sim",
         "api", "fleet", "cli")


def _modules() -> dict[str, tuple[set[str], set[str]]]:
    """module -> (imports run when it is imported, all its imports) of proprio_logs modules.
    Imports inside functions run later but run; those under ``if TYPE_CHECKING:`` never do."""
    out = {}
    for p in SRC.rglob("*.py"):
        mod = ".".join(("proprio_logs", *p.relative_to(SRC).with_suffix("").parts)).removesuffix(".__init__")
        runtime: set[str] = set()
        every: set[str] = set()

        def visit(node: ast.AST, typing_only: bool, runtime: set[str] = runtime, every: set[str] = every) -> None:
            for child in ast.iter_child_nodes(node):
                guarded = typing_only or (
                    isinstance(child, ast.If) and isinstance(child.test, ast.Name) and child.test.id == "TYPE_CHECKING"
                )
                names: list[str] = []
                if isinstance(child, ast.ImportFrom) and child.module and child.module.startswith("proprio_logs"):
                    names = [child.module, *(f"{child.module}.{a.name}" for a in child.names)]
                elif isinstance(child, ast.Import):
                    names = [a.name for a in child.names if a.name.startswith("proprio_logs")]
                every.update(names)
                if not guarded:
                    runtime.update(names)
                visit(child, guarded)

        visit(ast.parse(p.read_text()), False)
        out[mod] = (runtime, every)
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


def test_imports_form_no_circle() -> None:
    mods = _modules()
    graph = {
        m: {t for t in runtime if t in mods and not m.startswith(t + ".") and t != m}  # a parent package runs first anyway
        for m, (runtime, _) in mods.items()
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
