"""`rolldrake validate`: the analysis' predictions checked in Drake."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.cli.errors import OutputError, writing


def register(sub) -> None:
    p = sub.add_parser(
        "validate",
        help="check the analysis' predictions against Drake runs (validation.json, validation.md, plots); "
        "exit 1 when a row with a verdict fails",
        description="Check the analysis' predictions against Drake runs. Exit status: 0 when every row with a "
        "verdict passes, 1 when one fails (rows of kind 'measured' have no verdict and never count), 2 on bad input.",
    )
    p.add_argument("--out", default="out/validate", help="output directory (default: out/validate)")
    p.add_argument("--quick", action="store_true", help="shorter runs (the tests use this)")
    p.set_defaults(func=cmd_validate)


def cmd_validate(args) -> int:
    from rolldrake.simulation.validation.suite import run_validation

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {args.out}: not a directory")
    with writing(f"--out {args.out}"):  # Ctrl-C: cli.errors.answer
        rows = run_validation(out, args.quick, progress=lambda msg: print(msg, file=sys.stderr))
    return report(rows, out)


def report(rows, out) -> int:
    """The per-topic counts on stdout, each failing row with a verdict on
    stderr; 1 when one fails, else 0 (measured rows have no verdict)."""
    from rolldrake.simulation.validation.report import counts

    for topic in dict.fromkeys(w.topic for w in rows):
        n = counts([w for w in rows if w.topic == topic])
        print(
            f"{topic}: {n['passed']} of {n['verdicts']} rows pass"
            + (f", {n['measured']} measured" if n["measured"] else "")
        )
    n = counts(rows)
    failed = [w for w in rows if w.failed]
    print(
        f"{n['passed']} of {n['verdicts']} rows with a verdict pass, {n['failed']} fail; {n['measured']} measured "
        f"with no verdict; wrote {out}/validation.json, validation.md and plots"
    )
    for w in failed:
        print(
            f"FAILED: {w.topic}: {w.name} ({w.contact_model}): predicted {w.predicted:.4g}, measured {w.measured:.4g}",
            file=sys.stderr,
        )
    return 1 if failed else 0
