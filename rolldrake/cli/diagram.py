"""`rolldrake diagram`: the block diagram of a run, compact (default) or Drake's full dump."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from rolldrake.cli.errors import writing
from rolldrake.inputs.errors import InputError


def register(sub) -> None:
    from rolldrake.simulation.diagrams import RUN_NAMES

    d = sub.add_parser(
        "diagram", help="write a run's block diagram as .dot, .svg and .json (its systems and connections)"
    )
    d.add_argument("--run", default="track", help=f"which run: {', '.join(RUN_NAMES)} (default: track)")
    d.add_argument("--scenario", help="the run's scenario file (default: the run's own)")
    d.add_argument("--grasp", help="grasp YAML instead of the scenario's (track)")
    d.add_argument(
        "--full", action="store_true", help="Drake's complete Graphviz dump (every port) instead, as RUN_full.dot/.svg"
    )
    d.add_argument("--out", default="diagrams", help="output directory (default: diagrams)")
    d.set_defaults(func=cmd_diagram)


def cmd_diagram(args) -> int:
    from rolldrake.simulation.diagrams import RUN_NAMES, run_diagram
    from rolldrake.simulation.outputs.block_diagram import compact_dot, full_dot, structure, structure_json
    from rolldrake.simulation.scenario import ScenarioError

    if args.run not in RUN_NAMES:
        raise ScenarioError(f"--run {args.run}: unknown run (valid: {', '.join(RUN_NAMES)})")
    if args.run == "track":  # every input checked before anything is built (docs/decisions/input-limits.md)
        from rolldrake.cli.track import check_track_inputs

        check_track_inputs(args.scenario, args.grasp)
    diagram = run_diagram(args.run, args.scenario, args.grasp)
    if shutil.which("dot") is None:
        raise InputError("Graphviz `dot` not found (scripts/setup installs graphviz)")
    out = Path(args.out)
    files = {}
    if args.full:
        stem = f"{args.run}_full"
        files[f"{stem}.dot"] = full_dot(diagram)
    else:
        stem = args.run
        st = structure(diagram)
        files[f"{stem}.dot"] = compact_dot(st, f"rolldrake {args.run}: {st.name}")
        files[f"{stem}.json"] = structure_json(st)
    svg = subprocess.run(
        ["dot", "-Tsvg"], input=files[f"{stem}.dot"], capture_output=True, text=True, check=True
    ).stdout
    files[f"{stem}.svg"] = svg
    with writing(args.out, "write the diagram"):
        out.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            (out / name).write_text(text, encoding="utf-8")
    print(f"wrote {', '.join(str(out / n) for n in files)}")
    return 0
