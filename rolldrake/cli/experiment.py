"""`rolldrake experiment`: the Section IX experiment (Fig. 7), eq. 28 velocity servo."""

from __future__ import annotations

import sys
from pathlib import Path

from ..analysis.grasp import GraspError
from . import EXIT_BAD_INPUT

EXIT_INTERRUPTED = 130


def register(sub) -> None:
    p = sub.add_parser("experiment", help="simulate the Section IX experiment (three three-joint fingers, eq. 28 velocity servo)")
    p.add_argument("--scenario", help="experiment scenario YAML (default: models/scenarios/sec9.yaml)")
    p.add_argument("--contact", choices=("point", "hydroelastic"), help="override the scenario's contact model")
    p.add_argument("--feed-forward", action="store_true", help="theta_dot = J_F^+ C (zeta_d_dot + K (zeta_d - zeta)) instead of eq. 28")
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    p.add_argument("--out", default="out/experiment", help="output directory (default: out/experiment)")
    p.add_argument("--meshcat", action="store_true", help="keep the Meshcat server open after the run")
    p.set_defaults(func=cmd_experiment)


def cmd_experiment(args) -> int:
    from ..simulation.experiment import (
        load_experiment,
        make_experiment_diagram,
        simulate_experiment,
        validate_experiment,
        write_experiment_outputs,
    )
    from ..simulation.scenario import ScenarioError, check_flag, validate

    from ..simulation.tracking import clear_outputs

    out = Path(args.out)
    try:
        clear_outputs(out, ("log.npz", "summary.json", "experiment.png", "replay.html"))  # before the inputs are read
    except OSError as e:
        print(f"error: {args.out}: cannot clear the old outputs ({e.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        sc = load_experiment(args.scenario, args.contact)
        if args.feed_forward:
            sc.eq28.feed_forward = True
        if args.duration is not None:
            check_flag("--duration", "duration", args.duration)
            sc.duration = args.duration
            validate(sc)
            validate_experiment(sc)
        from ..simulation.builders import make_meshcat

        meshcat = make_meshcat(live=args.meshcat)
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
        stop = getattr(args, "stop", None)
        es = make_experiment_diagram(sc, meshcat, stop=stop)
        result = simulate_experiment(es, sc)
        written = write_experiment_outputs(es, sc, result, out, meshcat, stop=stop)
    except (ScenarioError, GraspError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"error: {args.out}: cannot write the outputs ({e.strerror})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    s = result.summary
    if stop:  # during the run or while writing its outputs: one line, the outputs up to then
        print(f"interrupted by {stop.name} at t = {s['t_end']:.3f} s: wrote {out}/{', '.join(written)}", file=sys.stderr)
        return stop.exit_status
    err = ", ".join(f"{k} {v:+.2e}" for k, v in s["final_error"].items())
    print(f"{s['contact_model']} contact, {s['controller']} (K = {s['eq28']['k']:g}/s): t = {s['t_end']:.3f} s, final error {err}")
    lag = ", ".join(f"{k} {v * 1e3:.3f}" for k, v in s["max_lag_during_moves"].items() if v is not None)
    settle = f"{s['settling_time_after_moves']:.3f} s" if s["settling_time_after_moves"] is not None else "not settled"
    end = ", ".join(f"{k} {v * 1e3:+.3f}" for k, v in s["error_at_moves_end"].items() if v is not None)
    print(f"max error during the moves (mm or mrad) {lag}; at their end {end}; within tolerance {settle} after them")
    slip = f"{s['max_slip_speed']:.2e} m/s" if s["max_slip_speed"] is not None else "-"
    fmin = f"{s['min_normal_force']:.3f} N" if s["min_normal_force"] is not None else "-"
    print(f"max slip speed {slip}, min normal force {fmin}, realtime factor {s['realtime_factor']:.2f}; "
          f"wrote {out}/log.npz, summary.json, experiment.png, replay.html")  # fmt: skip
    if result.failure:
        print(f"FAILED: {result.failure} (logs up to then are in {out})", file=sys.stderr)
        return EXIT_INTERRUPTED if result.failure.startswith("interrupted") else 1
    if args.meshcat and sys.stdin.isatty():
        input("Meshcat is open (replay with its Animation controls); press Enter to quit. ")
    return 0
