"""`rolldrake experiment`: the Section IX experiment (Fig. 7), eq. 28 velocity servo."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.cli.errors import writing
from rolldrake.cli.runs import (
    add_sensing_and_force,
    failure_status,
    keep_meshcat_open,
    print_contacts,
    simulate_and_write,
)


def register(sub) -> None:
    p = sub.add_parser(
        "experiment", help="simulate the Section IX experiment (three three-joint fingers, eq. 28 velocity servo)"
    )
    p.add_argument("--scenario", help="experiment scenario YAML (default: models/scenarios/sec9.yaml)")
    p.add_argument("--contact", choices=("point", "hydroelastic"), help="override the scenario's contact model")
    p.add_argument(
        "--feed-forward",
        action="store_true",
        help="theta_dot = J_F^+ C (zeta_d_dot + K (zeta_d - zeta)) instead of eq. 28",
    )
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    add_sensing_and_force(p, "eq. 28")
    p.add_argument("--out", default="out/experiment", help="output directory (default: out/experiment)")
    p.add_argument("--meshcat", action="store_true", help="keep the Meshcat server open after the run")
    p.set_defaults(func=cmd_experiment)


def cmd_experiment(args) -> int:
    from rolldrake.simulation.runs.experiment import (
        load_experiment,
        make_experiment_diagram,
        simulate_experiment,
        validate_experiment,
        write_experiment_outputs,
    )
    from rolldrake.simulation.runs.output import clear_outputs
    from rolldrake.simulation.scenario import check_flag, validate

    out = Path(args.out)
    with writing(args.out, "clear the old outputs"):
        clear_outputs(out, ("log.npz", "summary.json", "experiment.png", "replay.html"))  # before the inputs are read
    with writing(args.out):
        sc = load_experiment(args.scenario, args.contact)
        if args.feed_forward:
            sc.eq28.feed_forward = True
        if args.sensing:
            sc.sensing = args.sensing
        if args.duration is not None:
            check_flag("--duration", "duration", args.duration)
            sc.duration = args.duration
            validate(sc)
            validate_experiment(sc)

        def make(sc, meshcat, stop=None):
            return make_experiment_diagram(sc, meshcat, force=getattr(args, "force", False), stop=stop)

        result, written = simulate_and_write(args, sc, out, make, simulate_experiment, write_experiment_outputs)
    s = result.summary
    stop = getattr(args, "stop", None)
    if stop:  # during the run or while writing its outputs: one line, the outputs up to then
        print(
            f"interrupted by {stop.name} at t = {s['t_end']:.3f} s: wrote {out}/{', '.join(written)}", file=sys.stderr
        )
        return stop.exit_status
    err = ", ".join(f"{k} {v:+.2e}" for k, v in s["final_error"].items())
    print(
        f"{s['contact_model']} contact, {s['controller']} (K = {s['eq28']['k']:g}/s): t = {s['t_end']:.3f} s, final "
        f"error {err}"
    )
    lag = ", ".join(f"{k} {v * 1e3:.3f}" for k, v in s["max_lag_during_moves"].items() if v is not None)
    settle = f"{s['settling_time_after_moves']:.3f} s" if s["settling_time_after_moves"] is not None else "not settled"
    end = ", ".join(f"{k} {v * 1e3:+.3f}" for k, v in s["error_at_moves_end"].items() if v is not None)
    if end:
        print(
            f"max error during the moves (mm or mrad) {lag}; at their end {end}; within tolerance {settle} after them"
        )
    else:
        print(f"the run ended before its moves did (max error so far, mm or mrad: {lag or '-'})")
    print_contacts(s, f"{out}/log.npz, summary.json, experiment.png, replay.html", force_format=".3f")
    if result.failure:
        return failure_status(result.failure, out)
    keep_meshcat_open(args)
    return 0
