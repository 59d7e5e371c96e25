"""`rolldrake lift`: Section X, two cylinders lifted from a table by
constant finger torques; `--sweep` runs the constant-torque grid (Fig. 8,
the rule and the statics of the push as prediction); `--push` tests the
paper's rule as stated, on prescribed horizontal pushes of the finger links."""

import json
import math
import sys
from pathlib import Path

from rolldrake.cli.errors import writing
from rolldrake.cli.runs import keep_meshcat_open, simulate_and_write


def register(sub) -> None:
    p = sub.add_parser(
        "lift", help="Section X: lift two cylinders from a table by constant finger torques (--sweep: the rule tested)"
    )
    p.add_argument("--scenario", help="lift scenario YAML (default: models/scenarios/lift.yaml)")
    p.add_argument(
        "--contact", choices=("point", "hydroelastic"), help="contact model (default: the scenario's, point)"
    )
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's; 1 s per sweep cell)")
    p.add_argument("--out", help="output directory (default: out/lift, or out/lift_sweep with --sweep)")
    p.add_argument("--meshcat", action="store_true", help="keep the Meshcat server open after the run")
    p.add_argument("--sweep", action="store_true", help="run the grid of contact angles x frictions x torque levels")
    p.add_argument(
        "--push",
        action="store_true",
        help="run the grid of prescribed horizontal pushes (contact heights x frictions x radius ratios)",
    )
    p.add_argument(
        "--heights",
        help="with --push: comma-separated finger contact heights above the objects' contact line [R1] "
        "(default 0.3..-0.5; each finger takes every one)",
    )
    p.add_argument("--ratios", help="with --push: comma-separated radius ratios R2/R1 (default 1,0.7,0.5)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="with --sweep or --push: a running Dask scheduler (tcp://HOST:PORT); default a local cluster",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=2,
        help="with --sweep or --push: worker processes of the local cluster (default 2)",
    )
    p.add_argument("--verbose", action="store_true", help="with --sweep: let Dask's own warnings and logs through")
    p.add_argument(
        "--angles", help="with --sweep: comma-separated contact angles on the left disc [deg] (default 150..230)"
    )
    p.add_argument(
        "--frictions",
        help="with --sweep or --push: comma-separated friction coefficients "
        "(default 0.2,0.4,0.8,1.2; with --push 0.2,0.5,1)",
    )
    p.add_argument(
        "--forces",
        help="with --sweep: comma-separated push forces [N] the torques exert at the start (default 2.5,5,10)",
    )
    p.set_defaults(func=cmd_lift)


def make_lift_diagram(scenario: str | None = None, contact: str | None = None, meshcat=None):
    """The lift diagram of a scenario file (for `rolldrake diagram --run lift`)."""
    from rolldrake.simulation.runs.lift import load_lift_scenario
    from rolldrake.simulation.runs.lift import make_lift_diagram as make

    sc = load_lift_scenario(scenario)
    if contact:
        sc.plant.contact_model = _contact_model(contact)
    return make(sc, meshcat)


def _contact_model(name: str) -> str:
    # rigid links on the rigid table have no hydroelastic representation: point contact for those pairs only
    return "hydroelastic_with_fallback" if name == "hydroelastic" else name


def _numbers(text: str | None, flag: str, default, positive: bool = True) -> tuple:
    from rolldrake.simulation.scenario import ScenarioError

    if text is None:
        return tuple(default)
    try:
        vals = tuple(float(x) for x in text.split(","))  # an empty entry ('150,,230') is an error too
    except ValueError:
        raise ScenarioError(f"{flag}: expected comma-separated numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) and (v > 0 or not positive) for v in vals):
        raise ScenarioError(f"{flag}: expected {'positive ' if positive else ''}finite numbers, got {text!r}")
    return vals


def cmd_lift(args) -> int:
    from rolldrake.simulation.runs.lift import OUTPUT_FILES
    from rolldrake.simulation.runs.output import clear_outputs
    from rolldrake.simulation.scenario import ScenarioError, check_flag

    default_out = "out/lift_push" if args.push else "out/lift_sweep" if args.sweep else "out/lift"
    with writing(args.out or default_out):  # Ctrl-C: cli.errors.answer
        if args.push and args.sweep:
            raise ScenarioError("--push and --sweep are two grids: give one")
        if not args.push and (args.heights or args.ratios):
            raise ScenarioError("--heights and --ratios go with --push")
        if args.push and (args.angles or args.forces):
            raise ScenarioError("--angles and --forces go with --sweep")
        if args.push:
            return _push(args)
        if not args.sweep:  # an earlier run's outputs go first, also when the inputs are then refused
            clear_outputs(Path(args.out or "out/lift"), OUTPUT_FILES)
        if args.workers < 1:
            raise ScenarioError(f"--workers: must be at least 1, got {args.workers}")
        if not args.sweep and (args.scheduler or args.angles or args.frictions or args.forces):
            raise ScenarioError("--scheduler, --angles, --frictions and --forces go with --sweep (or --push)")
        if args.duration is not None:  # the lift's and the sweep cells' duration, in the table's range
            check_flag("--duration", "duration", args.duration)
        return _sweep(args) if args.sweep else _lift(args)


def _lift(args) -> int:
    from rolldrake.simulation.runs.lift import (
        lift_start,
        lift_verdict,
        load_lift_scenario,
        simulate_lift,
        write_lift_outputs,
    )
    from rolldrake.simulation.runs.lift import make_lift_diagram as make

    out = Path(args.out or "out/lift")
    sc = load_lift_scenario(args.scenario)
    if args.contact:
        sc.plant.contact_model = _contact_model(args.contact)
    if args.duration is not None:
        sc.duration = args.duration
    lift_start(sc)  # bad grasps and finger geometry fail here, before Meshcat starts
    result, written = simulate_and_write(args, sc, out, make, simulate_lift, write_lift_outputs)
    s = result.summary
    stop = getattr(args, "stop", None)
    if stop:  # during the run or while writing its outputs: one line, the outputs up to then
        print(f"{result.failure or f'interrupted by {stop.name}'}: wrote {out}/{', '.join(written)}", file=sys.stderr)
        return stop.exit_status
    rise = ", ".join(f"{k} {v:+.2f} R" for k, v in s.get("rise_in_radii", {}).items())
    rot = ", ".join(f"{k} {v:+.2f} rad" for k, v in s.get("rotation", {}).items())
    lo = f"{s['lift_off_time']:.3f} s" if s.get("lift_off_time") is not None else "never"
    print(f"{s['contact_model']} contact: t = {s['t_end']:.3f} s, rise {rise}, rotation {rot}, lift-off {lo}")
    sp = ", ".join(f"{k} {v * 1e3:.3f} mm/s" for k, v in s.get("max_speed_last_window", {}).items())
    eq6 = s.get("eq6_check") or {}
    e6 = f", eq. 6 vs simulation {eq6['relative_error'] * 100:.1f} %" if "relative_error" in eq6 else ""
    print(
        f"final speeds {sp}, max slip {s.get('max_slip_speed', float('nan')):.3g} m/s, torques constant (max change "
        f"{s.get('torque_max_change', 0):.1g}){e6}; "
        f"wrote {out}/log.npz, summary.json, lift.png, replay.html"
    )
    why = lift_verdict(s)
    if why:
        print(f"FAILED: {why} (logs are in {out})", file=sys.stderr)
        return 1
    print("lifted: both cylinders off the table, at rest, enveloped by the links")
    keep_meshcat_open(args)
    return 0


def _sweep(args) -> int:
    from rolldrake.grids import cluster
    from rolldrake.grids import lift_sweep as ls_
    from rolldrake.simulation.runs.lift import lift_start, load_lift_scenario
    from rolldrake.simulation.scenario import ScenarioError

    out = Path(args.out or "out/lift_sweep")
    lift_start(load_lift_scenario(args.scenario))  # bad scenarios fail here, once, not in every cell
    axes = [
        _numbers(args.angles, "--angles", ls_.DEFAULT_ANGLES),
        _numbers(args.frictions, "--frictions", ls_.DEFAULT_FRICTIONS),
        _numbers(args.forces, "--forces", ls_.DEFAULT_PUSH_FORCES),
    ]
    cluster.check_sweep_grid(axes, "--angles x --frictions x --forces", args.scheduler, args.workers)
    cells = ls_.build_grid(
        *axes,
        _contact_model(args.contact or "point"),
        args.duration if args.duration is not None else 1.0,
        args.scenario,
    )
    for a in (c["alpha_deg"] for c in cells):
        if not 90.0 < a < 270.0:
            raise ScenarioError(f"--angles: {a:g} deg is not on the outer side of the left disc (90 < alpha < 270)")
    import time

    wall0 = time.perf_counter()
    rows = ls_.run_cells(cells, args.scheduler, args.workers, progress=sys.stderr.isatty())
    wall = time.perf_counter() - wall0
    not_run = sum(1 for r in rows if r.get("failure") == "interrupted")
    out.mkdir(parents=True, exist_ok=True)
    ls_.write_csv(rows, out / "sweep.csv")
    agree = ls_.agreement(rows)
    summary = {
        "cells": len(rows),
        "wall_time": wall,
        "scheduler": args.scheduler or f"LocalCluster({args.workers} workers)",
        "grid": {
            "alpha_deg": sorted({c["alpha_deg"] for c in cells}),
            "friction": sorted({c["friction"] for c in cells}),
            "push_force": sorted({c["push_force"] for c in cells}),
            "duration": cells[0]["duration"],
            "contact_model": cells[0]["contact_model"],
        },
        "lifted_means": "both discs >= lift_threshold radii up, off the table and slower than rest_speed over the last "
        "rest_window s (the scenario's)",
        "agreement": agree,
        "interrupted": bool(not_run),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    ls_.plot_sweep(rows, out / "sweep.png")
    if not_run:
        print(f"interrupted: {out / 'sweep.csv'} holds the {len(rows) - not_run} cells done", file=sys.stderr)
        return cluster.GUARD.exit_status
    a = agree
    print(
        f"{len(rows)} cells in {wall:.1f} s: rule and runs agree in {a['agreement'] * 100:.0f} % of {a['cells_run']} "
        "cells run "
        f"({a['infeasible_starts']} infeasible starts); rule said lift: {a['rule_lift_and_lifted']} lifted, "
        f"{a['rule_lift_not_lifted']} not; "
        f"rule said no lift: {a['rule_no_lift_not_lifted']} not lifted, {a['rule_no_lift_but_lifted']} lifted; "
        f"the rule and the statics of the push agree in {a['prediction']['agree']}; lifted rolling "
        f"{a['rolled_or_slid']['lifted_rolled']}, sliding {a['rolled_or_slid']['lifted_slid']}; wrote "
        f"{out}/sweep.csv, sweep.png, summary.json"
    )
    return 0


def _push(args) -> int:
    from rolldrake.grids import lift_push as lp
    from rolldrake.simulation.runs.lift import lift_start, load_lift_scenario
    from rolldrake.simulation.scenario import ScenarioError

    if args.workers < 1:
        raise ScenarioError(f"--workers: must be at least 1, got {args.workers}")
    if args.contact or args.duration is not None or args.meshcat:
        raise ScenarioError(
            "--contact, --duration and --meshcat do not go with --push (point contact, the push's time)"
        )
    out = Path(args.out or "out/lift_push")
    lift_start(load_lift_scenario(args.scenario))  # bad scenarios fail here, once
    heights = _numbers(args.heights, "--heights", lp.DEFAULT_HEIGHTS, positive=False)
    if any(h == 0 for h in heights):  # exact: on the line the rule makes no claim either way and L is singular
        raise ScenarioError("--heights: 0 is on the objects' contact line (the push cannot move rigid discs there)")
    cells = lp.build_push_grid(
        heights,
        _numbers(args.frictions, "--frictions", lp.DEFAULT_FRICTIONS),
        _numbers(args.ratios, "--ratios", lp.DEFAULT_RATIOS),
        args.scenario,
    )
    rows = lp.run_push_cells(cells, args.scheduler, args.workers, progress=sys.stderr.isatty())
    out.mkdir(parents=True, exist_ok=True)
    v = lp.verdict(rows)
    (out / "rows.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "summary.json").write_text(json.dumps(v, indent=2) + "\n")
    lp.plot_push(rows, out / "push.png")
    not_run = sum(1 for r in rows if r.get("failure") == "interrupted")
    if not_run:
        from rolldrake.grids import cluster

        print(f"interrupted: {out / 'rows.json'} holds the {len(rows) - not_run} cells done", file=sys.stderr)
        return cluster.GUARD.exit_status
    i, o = v["inside_claim"], v["outside_claim"]
    print(
        f"{v['cells']} pushes ({v['infeasible_starts']} infeasible starts): inside the rule's claim "
        f"{i['cells']} cells, {i['rose']} rose, eq. 6's direction met in {i['eq6_direction_met']}, "
        f"{i['rolled']} rolled, {i['slid']} slid; outside it {o['cells']} cells (no verdict), {o['rose']} rose; "
        f"wrote {out}/rows.json, summary.json, push.png"
    )
    return 0
