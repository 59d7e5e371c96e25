"""`rolldrake track`."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..analysis.grasp import GraspError
from . import EXIT_BAD_INPUT

EXIT_INTERRUPTED = 130


def register(sub) -> None:
    p = sub.add_parser("track", help="simulate a tracking run in Drake (default: the Fig. 6 run)")
    p.add_argument("--scenario", help="scenario YAML (default: the Fig. 6 run, models/scenarios/fig6.yaml)")
    p.add_argument("--grasp", help="grasp YAML to simulate instead of the scenario's (a hand is generated for it unless --hand)")
    p.add_argument("--hand", help="SDF hand file (fingers named as in the grasp)")
    p.add_argument("--joints", type=int, help="joints per finger of a generated hand (default 2)")
    p.add_argument("--move", action="append", default=[], metavar="NAME=DELTA",
                   help="move zeta component NAME by DELTA (m or rad) over the first second; repeatable")  # fmt: skip
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    p.add_argument("--contact", choices=("point", "hydroelastic"), help="override the scenario's contact model")
    p.add_argument("--force", action="store_true", help="simulate a grasp that fails Condition 1 or 3")
    p.add_argument("--out", default="out/track", help="output directory (default: out/track)")
    p.add_argument("--meshcat", action="store_true",
                   help="serve Meshcat on 127.0.0.1 (URL printed) during the run and keep it open after it")  # fmt: skip
    p.set_defaults(func=cmd_track)


def scenario_from_args(args):
    """The scenario of the command line: --scenario (the Fig. 6 run by
    default), or Scenario()'s plain defaults for --grasp alone, then the flags."""
    from ..simulation.scenario import Move, Scenario, ScenarioError, check_flag, load_scenario, validate

    if args.grasp and not args.scenario:
        sc = Scenario(grasp=args.grasp)
        sc.source = "<command line>"
        if args.contact:
            sc.plant.contact_model = args.contact
    else:
        sc = load_scenario(args.scenario, args.contact)
        if args.grasp:
            sc.grasp, sc.hand = args.grasp, ""
    if args.hand:
        sc.hand = args.hand
    sc.flags = {k: f for k, f in (("grasp", "--grasp"), ("hand", "--hand")) if getattr(args, k)}
    if args.joints is not None:
        if args.hand:
            raise ScenarioError("--joints: sets the fingers of a generated hand; --hand names a hand file")
        check_flag("--joints", "generated_hand.joints", args.joints)
        sc.hand = ""  # --joints asks for a generated hand
        sc.generated_hand.joints = args.joints
    if args.move:
        sc.moves = []
    for text in args.move:
        name, eq, value = text.partition("=")
        try:
            delta = float(value)
        except ValueError:
            delta = math.nan
        if not eq or not name or not math.isfinite(delta):
            raise ScenarioError(f"--move: expected NAME=DELTA with a finite number, got {text!r}")
        check_flag(f"--move {text}", "moves[].delta", delta)
        sc.moves.append(Move(zeta=name.strip(), delta=delta, start=0.0, end=1.0))
    if args.duration is not None:
        check_flag("--duration", "duration", args.duration)
        sc.duration = args.duration
    if args.move or args.duration is not None or args.joints is not None:
        validate(sc)
    return sc


def cmd_track(args) -> int:
    from ..simulation.stop import StopRequest
    from ..simulation.tracking import clear_outputs

    out = Path(args.out)
    # SIGINT, SIGTERM: the run ends at its next log sample, outputs complete (installed by main() already)
    stop = getattr(args, "stop", None)
    if stop is None:
        stop = StopRequest().install()
    try:
        try:
            clear_outputs(out)  # first: an older run's files are never taken for this one's, whatever happens next
        except OSError as e:
            print(f"error: {args.out}: cannot remove the old outputs ({e.strerror})", file=sys.stderr)
            return EXIT_BAD_INPUT
        return _run_track(args, out, stop)
    except KeyboardInterrupt:  # a third signal, or SIGINT outside the handler's reach
        print(f"interrupted{' by ' + stop.name if stop else ''}; outputs may be missing from {out}", file=sys.stderr)
        return stop.exit_status if stop else EXIT_INTERRUPTED
    finally:
        stop.ignore_from_now()  # the process only exits after this


def _run_track(args, out: Path, stop) -> int:
    from ..simulation.builders import make_meshcat
    from ..simulation.scenario import ScenarioError
    from ..simulation.tracking import make_tracking_diagram, simulate_tracking, write_outputs

    try:
        sc = load_inputs(args, args.force)
    except (ScenarioError, GraspError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        # loopback only; without --meshcat an ephemeral port used only to record replay.html, never printed
        meshcat = make_meshcat(live=args.meshcat)
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
        ts = make_tracking_diagram(sc, meshcat, force=args.force, stop=stop)
        result = simulate_tracking(ts, sc)
        written = write_outputs(ts, sc, result, out, meshcat, stop=stop)
    except (ScenarioError, GraspError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"error: {args.out}: cannot write the outputs ({e.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    s = result.summary
    if stop:  # during the run or while writing its outputs: one line
        when = f"at t = {s['t_end']:.3f} s" if s["interrupted"] else f"while writing the outputs (run ended at t = {s['t_end']:.3f} s)"
        print(f"interrupted by {stop.name} {when}: wrote {out}/{', '.join(written)}", file=sys.stderr)
        return stop.exit_status
    err = ", ".join(f"{k} {v:+.2e}" for k, v in s["final_error"].items())
    print(f"{s['contact_model']} contact: t = {s['t_end']:.3f} s, final error {err}")
    slip = f"{s['max_slip_speed']:.2e} m/s" if s["max_slip_speed"] is not None else "-"
    fmin = f"{s['min_normal_force']:.2f} N" if s["min_normal_force"] is not None else "-"
    print(f"max slip speed {slip}, min normal force {fmin}, realtime factor {s['realtime_factor']:.2f}; "
          f"wrote {out}/{', '.join(written)}")  # fmt: skip
    if result.failure:
        print(f"FAILED: {result.failure} (logs up to then are in {out})", file=sys.stderr)
        return EXIT_INTERRUPTED if result.failure.startswith("interrupted") else 1
    if args.meshcat and sys.stdin.isatty():
        stop.restore()  # the run is over and written: Ctrl-C now just quits
        try:
            input("Meshcat is open (replay with its Animation controls); press Enter to quit. ")
        except (KeyboardInterrupt, EOFError):
            print(file=sys.stderr)
    return 0


def load_inputs(args, force: bool):
    """Every input of a run checked before anything is built (bad input:
    ScenarioError with one line naming the file and field): the scenario and
    the flags, the grasp file (named as the scenario's `grasp` field or
    --grasp), its Conditions, the hand file's readability, the zeta names."""
    from ..inputs import InputError, read_text
    from ..paths import resolve
    from ..simulation.builders import load_run_grasp
    from ..simulation.scenario import ScenarioError, check_zeta_names, field_name

    sc = scenario_from_args(args)
    # a flag's value is named by the flag alone, a file's field by file and field
    try:
        report = load_run_grasp(sc, force)[1]
    except GraspError as e:
        raise ScenarioError(f"{field_name(sc, 'grasp')}: {e}") from None
    if sc.hand:
        try:
            read_text(resolve(sc.hand), InputError)
        except InputError as e:
            raise ScenarioError(f"{field_name(sc, 'hand')}: {e}") from None
    zeta = report.motion.zeta
    for text, mv in zip(args.move, sc.moves):
        if mv.zeta not in zeta:
            raise ScenarioError(f"--move {text}: unknown zeta component {mv.zeta!r} (valid: {', '.join(zeta)})")
    check_zeta_names(sc, zeta)
    return sc


def check_track_inputs(scenario: str | None, grasp: str | None) -> None:
    """`load_inputs` for `rolldrake diagram --run track` (as `track` reads them, forced)."""
    import argparse

    ns = argparse.Namespace(scenario=scenario, grasp=grasp, hand=None, joints=None, move=[], duration=None, contact=None)
    load_inputs(ns, force=True)
