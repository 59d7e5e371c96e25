#!/usr/bin/env python
"""Re-run the bad-input corpus of tests/test_bad_inputs.py through the CLI
(in-process, as the tests do): each bad grasp given to `analyze` and as the base
grasp of a `map` spec; each bad scenario given to `track`, `experiment` (with
--duration 0.01; and the experiment's own bad scenarios), `lift` (and the lift's
own), `diagram --run track`, and as the base scenario of a `sweep` spec. Counts
the answers: clean (exit 2, one line 'error: FILE: FIELD: ...'), ran (a run or
sweep that a value in the file does not stop: a sweep's cells each with their
error in sweep.csv, or a scenario the experiment or diagram accepts), bug (exit 70),
other (any other status, more than one line, or an exception escaping main).

    python scripts/bad_input_corpus.py [--only KIND ...]

Prints each case that is neither clean nor ran, then one line per kind; exit 1 when
any case is a bug or other."""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import test_bad_inputs as corpus  # noqa: E402

from rolldrake import cli  # noqa: E402


def answer(argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = cli.main(argv)
        except BaseException as e:  # noqa: BLE001 - counted, not hidden
            return "other", f"{type(e).__name__}: {e}"
    lines = err.getvalue().splitlines()
    if status == 70:
        return "bug", lines
    if status == 2 and len(lines) == 1 and lines[0].startswith("error: "):
        return "clean", lines[0]
    if status == 0 and argv[0] == "sweep":  # a value only a run refuses (a hand file): each cell's error in sweep.csv
        return "ran", lines
    if status in (0, 1) and argv[0] in ("experiment", "diagram"):  # accepted: the run ran (failed or not), or drawn
        return "ran", lines
    return "other", (status, lines)


KINDS = (
    "grasps",
    "scenarios",
    "experiment scenarios",
    "lift scenarios",
    "diagram scenarios",
    "sweep base scenarios",
    "map base grasps",
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument(
        "--only", nargs="+", choices=KINDS, metavar="KIND", help=f"run these kinds only: {', '.join(KINDS)}"
    )
    args = ap.parse_args(argv)
    counts = {}
    with tempfile.TemporaryDirectory() as tmp:
        bad = Path(tmp) / "bad.yaml"

        def sweep_spec(p):  # the bad file as a sweep's base scenario (read by the same safe, typed loader)
            spec = Path(tmp) / "sweep.yaml"
            spec.write_text(f"scenario: {p}\nvary: {{settle_time: {{values: [0.02]}}}}\n")
            return str(spec)

        def map_spec(p):  # the bad file as a map's base grasp
            spec = Path(tmp) / "map.yaml"
            spec.write_text(f"grasp: {p}\nvary: {{friction: {{values: [0.5]}}}}\n")
            return str(spec)

        for kind, cases, argv in (
            ("grasps", corpus.GRASP_CASES + corpus.BYTE_GRASPS, lambda p: ["analyze", str(p), corpus.GOOD, "--json"]),
            (
                "scenarios",
                corpus.SCENARIO_CASES,
                lambda p: ["track", "--scenario", str(p), "--out", str(Path(tmp) / "o")],
            ),
            (
                "experiment scenarios",
                corpus.SCENARIO_CASES + corpus.EXPERIMENT_CASES,
                lambda p: ["experiment", "--scenario", str(p), "--duration", "0.01", "--out", str(Path(tmp) / "o")],
            ),
            (
                "lift scenarios",
                corpus.LIFT_CASES + corpus.SCENARIO_CASES,
                lambda p: ["lift", "--scenario", str(p), "--out", str(Path(tmp) / "o")],
            ),
            (
                "diagram scenarios",
                corpus.SCENARIO_CASES,
                lambda p: ["diagram", "--run", "track", "--scenario", str(p), "--out", str(Path(tmp) / "o")],
            ),
            (
                "sweep base scenarios",
                corpus.SCENARIO_CASES,
                lambda p: ["sweep", sweep_spec(p), "--out", str(Path(tmp) / "o")],
            ),
            (
                "map base grasps",
                corpus.GRASP_CASES + corpus.BYTE_GRASPS,
                lambda p: ["map", map_spec(p), "--out", str(Path(tmp) / "o")],
            ),
        ):
            if args.only and kind not in args.only:
                continue
            c = counts.setdefault(kind, {"tried": 0, "clean": 0, "ran": 0, "bug": 0, "other": 0})
            for label, text, _field in cases:
                bad.write_bytes(text if isinstance(text, bytes) else text.encode())
                verdict, detail = answer(argv(bad))
                c["tried"] += 1
                c[verdict] += 1
                if verdict not in ("clean", "ran"):
                    print(f"{kind} {label!r}: {verdict}: {detail}")
    for kind, c in counts.items():
        ran = f", ran {c['ran']}" if c["ran"] else ""
        print(
            f"{kind}: tried {c['tried']}, clean one-line answers {c['clean']}{ran}, bugs {c['bug']}, other {c['other']}"
        )

    return 1 if any(c["bug"] or c["other"] for c in counts.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
