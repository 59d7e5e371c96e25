"""`rolldrake validate`: the analysis' predictions checked in Drake."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.cli.errors import OutputError, writing


def register(sub) -> None:
    p = sub.add_parser(
        "validate", help="check the analysis' predictions against Drake runs (validation.json, validation.md, plots)"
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
    topics = dict.fromkeys(w.topic for w in rows)
    for topic in topics:
        mine = [w for w in rows if w.topic == topic]
        print(f"{topic}: {sum(w.passed for w in mine)} of {len(mine)} rows pass")
    failed = [w for w in rows if not w.passed and not w.finding]
    found = [w for w in rows if not w.passed and w.finding]
    print(
        f"{sum(w.passed for w in rows)} of {len(rows)} rows pass, {len(found)} fail as explained findings; "
        f"wrote {out}/validation.json, validation.md and plots"
    )
    for w in found:
        print(f"finding: {w.topic}: {w.name} ({w.contact_model}): {w.finding}")
    for w in failed:
        print(
            f"FAILED: {w.topic}: {w.name} ({w.contact_model}): predicted {w.predicted:.4g}, measured {w.measured:.4g}",
            file=sys.stderr,
        )
    return 1 if failed else 0
