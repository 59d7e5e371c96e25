"""What `rolldrake validate` writes about its rows: validation.md (one table
line per row, then the notes and findings: `validation_markdown`) and the
document of validation.json (`validation_document`)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from rolldrake.simulation.validation.rows import Row


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)
    return f"{x:.4g}"


def counts(rows: list[Row]) -> dict:
    """How many rows pass, fail as explained findings, and fail."""
    return {
        "passed": sum(w.passed for w in rows),
        "findings": sum((not w.passed) and bool(w.finding) for w in rows),
        "failed": sum((not w.passed) and not w.finding for w in rows),
    }


def validation_markdown(rows: list[Row]) -> str:
    """validation.md: the table of rows, the notes and the findings."""
    lines = [
        "| topic | name | contact | predicted | measured | largest error | tolerance | unit | passed |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for w in rows:
        verdict = "yes" if w.passed else ("no (finding)" if w.finding else "**no**")
        lines.append(
            f"| {w.topic} | {w.name} | {w.contact_model} | {_fmt(w.predicted)} | {_fmt(w.measured)} | "
            f"{_fmt(w.error)} | {_fmt(w.tolerance)} | {w.unit} | {verdict} |"
        )
    # the motion and contact_kinematics notes are one per contact model, the others name their row
    notes = [
        f"- {w.topic} ({w.contact_model}){'' if w.topic in ('motion', 'contact_kinematics') else ', ' + w.name}: "
        f"{w.note}"
        for w in rows
        if w.note
    ]
    notes += [f"- finding ({w.contact_model}): {w.finding}" for w in rows if w.finding and not w.passed]
    n = counts(rows)
    head = (
        "# Validation: theory against simulation\n\n"
        f"{n['passed']} of {len(rows)} rows pass; {n['findings']} fail as explained findings.\n\n"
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
