"""`rolldrake hand`: keep the hand `track` would generate for a grasp, as an
SDF file (`track --hand` reads it back, the same plant to the bit), a
drawing and a Meshcat page of the file's hand with the grasp's discs."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.analysis.grasp import GraspError
from rolldrake.cli.errors import writing


def register(sub) -> None:
    p = sub.add_parser(
        "hand",
        help="write the hand `track --grasp GRASP` would generate as DIR/hand.sdf (for `track --hand`), "
        "DIR/hand.png and DIR/hand.html (Meshcat)",
    )
    p.add_argument("grasp", metavar="GRASP", help="planar grasp YAML (e.g. models/grasps/fig3c.yaml)")
    p.add_argument("--joints", type=int, help="joints per finger (default 2, as `track --joints`)")
    p.add_argument("--out", default="out/hand", help="output directory (default: out/hand)")
    p.add_argument(
        "--meshcat", action="store_true", help="serve the hand in Meshcat on 127.0.0.1 (URL printed) and keep it open"
    )
    p.set_defaults(func=cmd_hand)


def cmd_hand(args) -> int:
    from rolldrake.cli.runs import keep_meshcat_open
    from rolldrake.inputs.typed import field_name
    from rolldrake.simulation.outputs.hand_plot import save_hand_png
    from rolldrake.simulation.plant.hand import HandError
    from rolldrake.simulation.plant.hand_file import hand_sdf
    from rolldrake.simulation.runs.builders import generated_designs, load_run_grasp, make_meshcat, publish_hand
    from rolldrake.simulation.runs.output import write_atomic, write_text
    from rolldrake.simulation.scenario import Scenario, ScenarioError, check_flag

    sc = Scenario(grasp=args.grasp)  # the scenario of `track --grasp GRASP [--joints N]`
    sc.source = "<command line>"
    sc.flags = {"grasp": "GRASP"}
    if args.joints is not None:
        check_flag("--joints", "generated_hand.joints", args.joints)
        sc.generated_hand.joints = args.joints
    try:
        grasp, report = load_run_grasp(sc, force=True)  # planar, Condition 2 (a hand for `track --force` too)
    except GraspError as e:
        raise ScenarioError(f"{field_name(sc, 'grasp')}: {e}") from None
    gen = sc.generated_hand
    designs = generated_designs(sc, grasp, report)  # no moves: the default envelope
    try:
        text = hand_sdf(
            designs,
            grasp,
            gen,
            sc.contact,
            note=f"The hand `rolldrake track --grasp {args.grasp} --joints {gen.joints}` generates, written by "
            f"`rolldrake hand {args.grasp} --joints {gen.joints}`: {len(designs)} fingers of {gen.joints} joints "
            f"designed for every zeta component moving by +-{gen.envelope_position:g} m / +-{gen.envelope_angle:g} "
            f"rad (docs/decisions/hand-design.md), {gen.link_mass:g} kg a link; the nominal posture is the middle "
            "of the joint limits.",
        )
    except HandError as e:
        raise ScenarioError(f"{args.grasp}: generated_hand: {e}") from None
    out = Path(args.out)
    title = (
        f"{Path(grasp.source).name}: {gen.joints}-joint fingers designed for zeta +-{gen.envelope_position * 1e3:g} "
        f"mm / +-{gen.envelope_angle * 1e3:g} mrad\n(nominal posture; x: finger contacts)"
    )
    with writing(args.out):
        out.mkdir(parents=True, exist_ok=True)
        write_text(out / "hand.sdf", text)
        write_atomic(out / "hand.png", lambda p: save_hand_png(p, grasp, designs, title))
        meshcat = make_meshcat(live=args.meshcat)
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
        sc.hand = str(out / "hand.sdf")  # the file just written, parsed as `track --hand` parses it
        publish_hand(sc, grasp, meshcat)
        write_atomic(out / "hand.html", lambda p: p.write_text(meshcat.StaticHtml()))
    print(
        f"wrote {out / 'hand.sdf'}, {out / 'hand.png'}, {out / 'hand.html'} ({len(designs)} fingers, {gen.joints} "
        "joints each)"
    )
    keep_meshcat_open(args)
    return 0
