#!/usr/bin/env python
"""Benchmark: median wall time of one full `rolldrake.analyze` (ranks,
dimensions, Conditions 1-3 with margin) for the Table I (c) grasp and for
chains of m discs held by two fingers each.

Run by hand:  python bench/analysis.py [--repeat N]
Reports cold (first analysis of a grasp shape: the MathematicalProgram is
built) and warm (same shape again: coefficients updated) medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import rolldrake  # noqa: E402
from rolldrake.analysis import lp  # noqa: E402
from rolldrake.analysis.grasp import grasp_from_dict  # noqa: E402
from conftest import chain_grasp_dict  # noqa: E402


def median_time(fn, repeat: int, cold: bool) -> float:
    times = []
    fn()  # import-time and first-call effects out of the way
    for _ in range(repeat):
        if cold:
            lp._CACHE.clear()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=300)
    args = ap.parse_args()
    cases = [("Table I (c)", rolldrake.load_grasp(ROOT / "models" / "grasps" / "fig3c.yaml"))]
    for m in (5, 10, 20, 50):
        cases.append((f"chain m={m}", grasp_from_dict(chain_grasp_dict(m), source=f"chain{m}")))
    print(f"{'grasp':<14} {'m':>3} {'n':>4} {'I_M':>4} {'cold [ms]':>10} {'warm [ms]':>10}  Cond.3")
    rows = []
    for name, g in cases:
        rep = max(5, args.repeat // (1 if g.m <= 2 else g.m))
        report = rolldrake.analyze(g)
        cold = median_time(lambda: rolldrake.analyze(g), rep, cold=True)
        warm = median_time(lambda: rolldrake.analyze(g), rep, cold=False)
        rows.append((g.m, warm))
        print(f"{name:<14} {g.m:>3} {g.n:>4} {report.I_M:>4} {cold * 1e3:>10.3f} {warm * 1e3:>10.3f}  {report.condition_3}")
    chain = [(m, t) for m, t in rows[1:]]
    print("\ngrowth with m (warm): " + ", ".join(
        f"x{t1 / t0:.1f} for m {m0}->{m1}" for (m0, t0), (m1, t1) in zip(chain, chain[1:])
    ))
    import math

    (m0, t0), (m1, t1) = chain[0], chain[-1]
    print(f"empirical exponent t ~ m^{math.log(t1 / t0) / math.log(m1 / m0):.2f} (m = {m0}..{m1})")


if __name__ == "__main__":
    main()
