"""What ``evaluate`` prints: the model line, per-recording, score, confusion and ablation tables."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rich.table import Table

from proprio_logs.cli._common import not_annotated, out, plural
from proprio_logs.cli._frames import pct


def print_report(
    model: Path, md: Any, ev: Any, rows: list, n_train: int, n_test: int, compared: list | None = None
) -> None:
    """The tables under the model line; the ablation's (``rows``) and the comparison on common
    steps (``compared``: `Evaluation` per model, this one first) last, where they ran."""
    out.print(
        f"[bold]{model.name}[/]: {md.kind}, profile {md.profile_name}, {'causal' if md.causal else 'centred'} window {md.window}, "
        f"{plural(len(ev.recordings), 'recording')}, coverage {pct(ev.coverage)}% of labelled steps"
    )
    if len(ev.recordings) > 1:
        out.print(_recordings_table(ev))
    out.print(_scores_table(ev, "Accuracy (core: steps near a transition removed)"))
    line = absent_line(ev)
    if line:
        out.print(line, highlight=False)
    not_annotated(ev.other_annotations_s, "not scored")
    out.print(_confusion_table(ev.all, ev.classes, "Confusion, all steps"))
    if rows:
        out.print(_ablation_table(rows, md.kind, n_train, n_test))
    if compared:
        out.print(_compare_table(compared))


def absent_line(ev: Any) -> str | None:
    """Which classes macro-F1 leaves out: those the test steps never have (None: all present)."""
    absent = ev.all.absent
    if not absent:
        return None
    return (
        f"macro-F1 over the {len(ev.classes) - len(absent)} classes present in the test steps; "
        f"absent: {', '.join(absent)}"
    )


def _scores_table(ev: Any, title: str) -> Any:
    t = Table(title=title, title_justify="left")
    t.add_column("class")
    t.add_column("steps", justify="right")
    t.add_column("acc % (all)", justify="right")
    t.add_column("steps core", justify="right")
    t.add_column("acc % (core)", justify="right")
    t.add_column("precision % (all)", justify="right")
    t.add_column("F1 % (all)", justify="right")
    for c in ev.classes:
        t.add_row(
            c,
            str(ev.all.per_class_n[c]),
            pct(ev.all.per_class_accuracy[c]),
            str(ev.core.per_class_n[c]),
            pct(ev.core.per_class_accuracy[c]),
            pct(ev.all.per_class_precision.get(c)),
            pct(ev.all.per_class_f1.get(c)),
        )
    t.add_section()
    t.add_row(
        "[bold]overall",
        str(ev.all.n),
        f"[bold]{pct(ev.all.accuracy)}",
        str(ev.core.n),
        f"[bold]{pct(ev.core.accuracy)}",
    )
    t.add_row("macro-F1", "", pct(ev.all.macro_f1), "", pct(ev.core.macro_f1))
    if ev.near is not None:
        t.add_row("near transitions", str(ev.near.n), pct(ev.near.accuracy), "", "")
    if ev.edge is not None and ev.edge.n:
        t.add_row("recording edges (padded window)", str(ev.edge.n), pct(ev.edge.accuracy), "", "")
    return t


def _confusion_table(scores: Any, classes: Any, title: str) -> Any:
    short = {c: c.replace("rotate_", "rot_") for c in classes}
    t = Table(title=title, title_justify="left")
    t.add_column("commanded ↓ predicted →", no_wrap=True)
    for c in classes:
        t.add_column(short[c], justify="right")
    for i, c in enumerate(classes):
        row = scores.confusion[i]
        t.add_row(c, *[f"[bold]{v}[/]" if i == j else (str(v) if v else "[dim]0[/]") for j, v in enumerate(row)])
    return t


def _recordings_table(ev: Any) -> Any:
    """Per-recording accuracy under the pooled figures."""
    t = Table(title="Per recording", title_justify="left")
    for col in ("recording", "steps", "acc % (all)", "acc % (core)"):
        t.add_column(col, justify="left" if col == "recording" else "right")
    for r in ev.recordings:
        t.add_row(r["recording"], str(r["n"]), pct(r["accuracy"]), pct(r["accuracy_core"]))
    return t


def _ablation_table(rows: list, kind: str, n_train: int, n_test: int) -> Any:
    common = rows[0].evaluation.common_steps if rows else None
    on = f", every input on the {common} labelled steps all cover" if common is not None else ""
    t = Table(
        title=f"Ablation ({kind}, trained on {plural(n_train, 'recording')}, tested on {n_test}{on})",
        title_justify="left",
    )
    just: Any
    for col, just in (
        ("input", "left"),
        ("attributes", "right"),
        ("acc % (all)", "right"),
        ("acc % (core)", "right"),
        ("acc % (near transitions)", "right"),
        ("macro-F1 % (all)", "right"),
        ("published %", "right"),
    ):
        t.add_column(col, justify=just)
    for r in rows:
        e = r.evaluation
        t.add_row(
            r.group,
            str(r.n_attributes),
            pct(e.all.accuracy),
            pct(e.core.accuracy),
            pct(e.near.accuracy if e.near else None),
            pct(e.all.macro_f1),
            f"{r.published:.2f}" if r.published else "-",
        )
    return t


def _compare_table(evs: list) -> Any:
    """The models side by side on the steps every one of them covers."""
    n = evs[0].common_steps
    t = Table(title=f"Compared on the {n} labelled steps every model covers", title_justify="left")
    for col in ("model", "own coverage %", "acc % (all)", "acc % (core)", "macro-F1 % (all)"):
        t.add_column(col, justify="left" if col == "model" else "right")
    for e in evs:
        t.add_row(e.model, pct(e.coverage), pct(e.all.accuracy), pct(e.core.accuracy), pct(e.all.macro_f1))
    return t
