"""What the run commands (track, experiment, lift) share: Meshcat for the
run, build-simulate-write, the contact line of the answer, the failure line
and keeping Meshcat open after the run."""

from __future__ import annotations

import sys

from rolldrake.cli.errors import EXIT_INTERRUPTED


def simulate_and_write(args, sc, out, make, simulate, write):
    """Meshcat (served live on 127.0.0.1 with --meshcat, its URL printed; else an
    ephemeral loopback port used only to record replay.html), then the run:
    `make(sc, meshcat, stop=)` -> system, `simulate(system, sc)` -> result,
    `write(system, sc, result, out, meshcat, stop=)` -> the files written.
    Returns (result, written)."""
    from rolldrake.simulation.runs.builders import make_meshcat

    meshcat = make_meshcat(live=args.meshcat)
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    stop = getattr(args, "stop", None)
    system = make(sc, meshcat, stop=stop)
    result = simulate(system, sc)
    return result, write(system, sc, result, out, meshcat, stop=stop)


def print_contacts(s: dict, wrote: str, force_format: str = ".2f") -> None:
    """The answer's contact line: slip, least normal force, realtime factor, files written."""
    slip = f"{s['max_slip_speed']:.2e} m/s" if s["max_slip_speed"] is not None else "-"
    fmin = f"{s['min_normal_force']:{force_format}} N" if s["min_normal_force"] is not None else "-"
    print(f"max slip speed {slip}, min normal force {fmin}, realtime factor {s['realtime_factor']:.2f}; wrote {wrote}")


def failure_status(failure: str, out) -> int:
    """0 for a run without failure; else the failure in one line and exit 1 (130 when interrupted)."""
    if not failure:
        return 0
    print(f"FAILED: {failure} (logs up to then are in {out})", file=sys.stderr)
    return EXIT_INTERRUPTED if failure.startswith("interrupted") else 1


def keep_meshcat_open(args) -> None:
    """With --meshcat on a terminal: wait for Enter (Ctrl-C now just quits), so the replay can be watched."""
    if not (args.meshcat and sys.stdin.isatty()):
        return
    stop = getattr(args, "stop", None)
    if stop is not None:
        stop.restore()  # the run is over and written
    try:
        input("Meshcat is open (replay with its Animation controls); press Enter to quit. ")
    except (KeyboardInterrupt, EOFError):
        print(file=sys.stderr)


def add_sensing_and_force(p, reader: str) -> None:
    """The --sensing and --force flags `track` and `experiment` share; `reader` names what reads zeta."""
    p.add_argument(
        "--sensing",
        choices=("state", "joints", "camera"),
        help=f"what {reader} reads zeta from: the simulator's true state, or the finger joints alone "
        "(rolling integrated from the starting grasp), or the joints corrected by a camera's frames (the "
        "scenario's camera); default: the scenario's (state)",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="simulate a grasp that fails Condition 1 or 3, or moves the workspace check refuses (a joint limit, "
        "a contact running off its pad, a near-singular or unreachable finger posture)",
    )
