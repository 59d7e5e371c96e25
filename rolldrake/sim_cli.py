"""`rolldrake track` and `rolldrake diagram`."""

from __future__ import annotations

import sys
from pathlib import Path

from .cli import EXIT_BAD_INPUT
from .grasp import GraspError
from .scenario import ScenarioError, load_scenario

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"


def register(sub) -> None:
    p = sub.add_parser("track", help="simulate the Fig. 6 tracking run in Drake")
    p.add_argument("--scenario", help="scenario YAML (default: models/scenarios/fig6.yaml)")
    p.add_argument("--contact", choices=("point", "hydroelastic"), help="override the scenario's contact model")
    p.add_argument("--out", default="out/track", help="output directory (default: out/track)")
    p.add_argument("--meshcat", action="store_true", help="keep the Meshcat server open after the run")
    p.set_defaults(func=cmd_track)
    d = sub.add_parser("diagram", help="write the block diagram as .dot and .svg under diagrams/")
    d.add_argument("--scenario")
    d.add_argument("--out", default=str(DIAGRAMS))
    d.set_defaults(func=cmd_diagram)


def cmd_track(args) -> int:
    from .simulation import simulate_tracking

    try:
        sc = load_scenario(args.scenario, args.contact)
        meshcat = None
        if args.meshcat:
            from pydrake.geometry import Meshcat

            meshcat = Meshcat()
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
        result = simulate_tracking(sc, Path(args.out), meshcat)
    except (ScenarioError, GraspError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"error: {args.out}: cannot write the outputs ({e.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    s = result.summary
    err = ", ".join(f"{k} {v:+.2e}" for k, v in s["final_error"].items())
    print(f"{s['contact_model']} contact: t = {s['t_end']:.3f} s, final error {err}")
    print(
        f"max slip speed {s['max_slip_speed']:.2e} m/s, min normal force {s['min_normal_force']:.2f} N, "
        f"realtime factor {s['realtime_factor']:.2f}; wrote {args.out}/log.npz, summary.json, tracking.png, replay.html"
    )
    if result.failure:
        print(f"FAILED: {result.failure} (logs up to then are in {args.out})", file=sys.stderr)
        return 1
    if args.meshcat and sys.stdin.isatty():
        input("Meshcat is open (replay with its Animation controls); press Enter to quit. ")
    return 0


def diagram_dot(sc) -> str:
    """The tracking diagram in Graphviz (one level deep), normalized so that
    the text depends only on the diagram's structure: Drake names nodes by
    system ids, which depend on what the process built before."""
    from pydrake.geometry import Meshcat

    from .simulation import make_tracking_diagram

    ts = make_tracking_diagram(sc, Meshcat())
    return normalize_dot(ts.diagram.GetGraphvizString(max_depth=1))


def normalize_dot(dot: str) -> str:
    """Renumber ids (digraph _N, clusterN, sN) by first appearance; sort edges."""
    import re

    ids = {}

    def renumber(m):
        return m.group(1) + ids.setdefault(m.group(2), str(len(ids)))

    dot = re.sub(r"\b(digraph _|cluster|s)(\d+)(?=[a-z:\s\[{]|$)", renumber, dot, flags=re.M)
    lines = dot.splitlines()
    edges = sorted(ln for ln in lines if "->" in ln)
    out, it = [], iter(edges)
    for ln in lines:
        out.append(next(it) if "->" in ln else ln)
    return "\n".join(out) + "\n"


def cmd_diagram(args) -> int:
    import subprocess

    try:
        sc = load_scenario(args.scenario)
    except (ScenarioError, GraspError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    dot = diagram_dot(sc)
    (out / "tracking.dot").write_text(dot)
    svg = subprocess.run(["dot", "-Tsvg"], input=dot, capture_output=True, text=True, check=True).stdout
    (out / "tracking.svg").write_text(svg)
    print(f"wrote {out / 'tracking.dot'} and {out / 'tracking.svg'}")
    return 0
