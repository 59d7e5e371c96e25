"""`rolldrake map SPEC.yaml`: Conditions 1-3 and the margin over a grid of grasp parameters, on Dask."""

from __future__ import annotations

import sys
from pathlib import Path

from rolldrake.cli.errors import check_outputs, writing


def add_cluster_arguments(p) -> None:
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler, e.g. tcp://HOST:8786 (default: a local cluster; "
        "maps of at most 8192 cells and sweeps of one run: the calling process)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core; at most 4 per core, 512 MiB each)",
    )
    p.add_argument("--verbose", action="store_true", help="let Dask's own warnings and logs through")


def register(sub) -> None:
    p = sub.add_parser("map", help="Conditions 1-3 and margin over a grid of grasp parameters (Dask)")
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", default="out/map", help="output directory (default: out/map)")
    add_cluster_arguments(p)
    p.add_argument("--no-plot", action="store_true", help="write map.csv and summary.json only")
    p.set_defaults(func=cmd_map)


def check_workers(args) -> None:
    """--workers and --scheduler, before anything is read: the count within the machine's
    limit, the address one Dask can dial (`grids.cluster`)."""
    from rolldrake.grids.cluster import check_address
    from rolldrake.grids.cluster import check_workers as check_count
    from rolldrake.grids.spec import SpecError

    check_count(args.workers)
    if args.workers is not None and args.scheduler is not None:
        raise SpecError("--workers: sets the local cluster; --scheduler names a running one")
    if args.scheduler is not None:
        check_address(args.scheduler)


def cmd_map(args) -> int:
    from rolldrake.grids.cluster import GUARD
    from rolldrake.grids.maps import load_map_spec, run_map, summarize_map, write_map

    out = Path(args.out)
    with writing(args.out):  # bad specs (SpecError), clusters (ClusterError), Ctrl-C: cli.errors.answer
        check_workers(args)
        check_outputs(out, ("map.csv", "map.csv.tmp", "summary.json", "map.png"))
        spec = load_map_spec(args.spec)
        out.mkdir(parents=True, exist_ok=True)
        run = run_map(spec, args.scheduler, args.workers)  # Ctrl-C: the chunks done are written below
        names = write_map(run, out, plot=not args.no_plot and not run.interrupted)
    s = summarize_map(run)
    print(
        f"{s['cells_done']}/{s['cells']} cells in {s['wall_time']:.1f} s on {s['workers']} workers: "
        f"Condition 3 in {s['condition_3']}, all three in {s['all_conditions']}, invalid {s['invalid']}; "
        f"wrote {', '.join(str(out / n) for n in names)}"
    )
    if run.interrupted:
        print(f"interrupted: {out / 'map.csv'} holds the {s['cells_done']} cells done", file=sys.stderr)
        return GUARD.exit_status
    return 0
