"""What `rolldrake validate` writes about its rows: validation.md (one table
line per row, then the notes: `validation_markdown`) and the
document of validation.json (`validation_document`)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from rolldrake.simulation.validation.rows import Row, budget_text


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)
    return f"{x:.4g}"


def counts(rows: list[Row]) -> dict:
    """How many rows with a verdict there are, pass and fail, and how many are measured (no verdict)."""
    verdicts = [w for w in rows if w.kind == "verdict"]
    return {
        "verdicts": len(verdicts),
        "passed": sum(bool(w.passed) for w in verdicts),
        "failed": sum(w.failed for w in rows),
        "measured": len(rows) - len(verdicts),
    }


def verdict_text(w: Row) -> str:
    """The passed column: yes, **no**, or "measured" (no verdict)."""
    return "measured" if w.kind == "measured" else ("yes" if w.passed else "**no**")


def validation_markdown(rows: list[Row]) -> str:
    """validation.md: the table of rows and the notes."""
    lines = [
        "| topic | name | contact | predicted | measured | largest error | tolerance | budget | unit | passed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for w in rows:
        verdict = verdict_text(w)
        lines.append(
            f"| {w.topic} | {w.name} | {w.contact_model} | {_fmt(w.predicted)} | {_fmt(w.measured)} | "
            f"{_fmt(w.error)} | {_fmt(w.tolerance)} | {budget_text(w.budget)} | {w.unit} | {verdict} |"
        )
    # the motion and contact_kinematics notes are one per contact model, the others name their row
    notes = [
        f"- {w.topic} ({w.contact_model}){'' if w.topic in ('motion', 'contact_kinematics') else ', ' + w.name}: "
        f"{w.note}"
        for w in rows
        if w.note
    ]
    n = counts(rows)
    head = (
        "# Validation: theory against simulation\n\n"
        f"{n['passed']} of {n['verdicts']} rows with a verdict pass, {n['failed']} fail; "
        f"{n['measured']} rows are measured differences with no verdict.\n\n"
    )
    return head + "\n".join(lines) + ("\n\nNotes:\n\n" + "\n".join(dict.fromkeys(notes)) if notes else "") + "\n"


def validation_document(rows: list[Row], quick: bool, settings: dict, wall_time: float, plots: list[str]) -> dict:
    """validation.json: the settings, the counts, the plots written and every row (non-finite numbers as null)."""
    return {
        "quick": quick,
        "settings": settings,
        **counts(rows),
        "wall_time": wall_time,
        "plots": plots,
        "rows": [
            {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(w).items()}
            for w in rows
        ],
    }
