#!/usr/bin/env python
"""Benchmark: a simulation sweep of Fig. 6 runs on Dask against the same runs
one after another in one process.

Run by hand:  python bench/sweeps.py [--runs 50] [--workers 2]

The cells are the Fig. 6 scenario (1 s, point contact, hand_fig3c.sdf) with
phi_B1's initial error spread over [-0.04, 0.04] rad. Both sides pay for
building each run's diagram; the sweep also pays for starting its local
cluster (included). Prints the machine's load (uptime) before and after.
"""

from __future__ import annotations

import argparse
import os
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    from rolldrake.grids.sweeps import run_tracking_sweep, sweep_spec_from_dict, tracking_cell

    spec = sweep_spec_from_dict(
        {
            "scenario": "package://rolldrake/scenarios/fig6.yaml",
            "vary": {"initial_error[left.phi]": {"from": -0.04, "to": 0.04, "steps": args.runs}},
        }
    )
    print(f"load average before: {os.getloadavg()}  (2-core machine, shared)")
    tracking_cell(spec.cells()[0])  # this process's imports and compiled kernels, as the workers load theirs
    t0 = time.perf_counter()
    seq = [tracking_cell(c) for c in spec.cells()]
    t_seq = time.perf_counter() - t0
    t0 = time.perf_counter()
    run = run_tracking_sweep(spec, workers=args.workers, progress=False)
    t_par = time.perf_counter() - t0
    fails = sum(r["failure"] != "none" for r in seq), int((run.table["failure"] != "none").sum())
    same = all(abs(a["final_error.right.y"] - b) == 0 for a, b in zip(seq, run.table["final_error.right.y"]))
    print(f"{args.runs} Fig. 6 runs one after another in one process: {t_seq:.1f} s, {args.runs / t_seq:.2f} runs/s")
    print(
        f"{args.runs} Fig. 6 runs on a local Dask cluster of {args.workers} workers (start-up included): "
        f"{t_par:.1f} s, "
        f"{args.runs / t_par:.2f} runs/s; ratio {t_seq / t_par:.2f}x"
    )
    print(f"failures: {fails[0]} sequential, {fails[1]} on Dask; final errors identical: {same}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
