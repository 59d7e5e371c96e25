"""`rolldrake sweep SPEC.yaml`: tracking runs over a grid of scenario fields, on Dask."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.cli.errors import check_outputs, writing
from rolldrake.cli.map import add_cluster_arguments, check_workers


def register(sub) -> None:
    p = sub.add_parser("sweep", help="tracking runs over a grid of scenario fields (Dask)")
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", default="out/sweep", help="output directory (default: out/sweep)")
    add_cluster_arguments(p)
    p.add_argument(
        "--timeout", type=float, metavar="S", help="wall-clock limit per run [s] (default: the spec's, else none)"
    )
    p.add_argument("--no-plot", action="store_true", help="write sweep.csv and summary.json only")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args) -> int:
    from rolldrake.grids.cluster import GUARD
    from rolldrake.grids.spec import SpecError
    from rolldrake.grids.sweeps import load_sweep_spec, run_tracking_sweep, summarize_sweep, write_sweep

    out = Path(args.out)
    with writing(args.out):  # bad specs (SpecError), clusters (ClusterError), Ctrl-C: cli.errors.answer
        check_workers(args)
        check_outputs(out, ("sweep.csv", "sweep.csv.tmp", "summary.json", "sweep.png"))
        if args.timeout is not None and not args.timeout > 0:
            raise SpecError(f"--timeout: must be positive, got {args.timeout}")
        spec = load_sweep_spec(args.spec)
        if args.timeout is not None:
            spec.timeout = args.timeout
        out.mkdir(parents=True, exist_ok=True)
        run = run_tracking_sweep(spec, args.scheduler, args.workers, csv_path=out / "sweep.csv")
        names = write_sweep(spec, run, out, plot=not args.no_plot and not run.interrupted)
    s = summarize_sweep(spec, run)
    kinds = ", ".join(f"{k} {v}" for k, v in s["failures"].items() if v)
    print(
        f"{s['runs_done']}/{s['runs']} runs in {s['wall_time']:.1f} s on {s['workers']} workers ({kinds}); "
        f"wrote {', '.join(str(out / n) for n in names)}"
    )
    if run.interrupted:
        print(f"interrupted: {out / 'sweep.csv'} holds the {s['runs_done']} runs done", file=sys.stderr)
        return GUARD.exit_status
    return 0
