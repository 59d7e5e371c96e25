#!/usr/bin/env python
"""Benchmark of the squeeze QP (run by hand):  python bench/squeeze_qp.py [--repeat N]

Warm per-call cost (median, us) of the controller's internal-force QP, 0.2 s
into the run of each of bench/track.py's grasps, interleaved in one process:
the compiled squeeze (`qp.squeeze_qp`, one numba call) against what the
controller did before: the MathematicalProgram built once, its coefficients
updated from the compiled rows and solved by Clarabel, both from the
controller's eq. 26 arguments (plant M, C v, tau_g included); the compiled
Goldfarb-Idnani solve alone (`qp.solve_qp`); |diff| is the largest
difference of the components against `reference.squeeze_qp_reference`.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from pydrake.solvers import ClarabelSolver, MathematicalProgram  # noqa: E402
from timing import median_us, per_call_cases  # noqa: E402

from rolldrake.simulation.numerics.kernels import contact_components, qp_constraints  # noqa: E402
from rolldrake.simulation.numerics.qp import solve_qp_dual  # noqa: E402
from rolldrake.simulation.numerics.reference import squeeze_qp_reference  # noqa: E402
from rolldrake.simulation.runs.tracking import make_simulator, make_tracking_diagram  # noqa: E402


def med(fn, n):
    return median_us(fn, n, warm=20)


def case(sc, repeat):
    ts = make_tracking_diagram(sc, None)
    sim = make_simulator(ts, sc)
    root = sim.get_mutable_context()
    sim.AdvanceTo(0.2)
    c = ts.controller
    x = ts.plant.GetPositionsAndVelocities(ts.plant.GetMyContextFromRoot(root))
    geom, desired = ts.estimator.geometry(x), c.desired_input.Eval(c.GetMyContextFromRoot(root))
    f = sc.internal_force

    def rows():
        return qp_constraints(c._dynamics.stacked(x), c._consts_t, tuple(geom), desired, c._gains_t, tuple(c._squeeze))

    r, lows, N, _, T, t = rows()
    n_k, w = N.shape[1], f.tangential_weight
    prog = MathematicalProgram()  # the controller's program before qp.py: built once, coefficients updated
    k = prog.NewContinuousVariables(n_k, "k")
    upper = np.full(len(lows), np.inf)
    binding = prog.AddLinearConstraint(r, lows, upper, k)
    cost = prog.AddQuadraticCost(2.0 * np.eye(n_k), np.zeros(n_k), k, is_convex=True)
    solver = ClarabelSolver()

    def before():
        r_, lows_, N_, _, T_, t_ = rows()
        binding.evaluator().UpdateCoefficients(r_, lows_, upper)
        cost.evaluator().UpdateCoefficients(2.0 * (np.eye(n_k) + w * T_.T @ T_), 2.0 * w * T_.T @ t_, w * t_ @ t_, True)
        result = solver.Solve(prog)
        return contact_components(N_ @ result.get_x_val(), geom.u) if result.is_success() else None

    H, g = 2.0 * (np.eye(n_k) + w * T.T @ T), 2.0 * w * T.T @ t
    _, _, status, steps = solve_qp_dual(H, g, r, lows, 0)
    got, want = c.internal_force_qp(x, geom, desired), squeeze_qp_reference(r, lows, N, T, t, geom.u, w)
    assert np.allclose(before(), want)
    times = {"compiled": [], "Clarabel": [], "solve": []}
    for _ in range(3):  # interleaved
        times["compiled"].append(med(lambda: c.internal_force_qp(x, geom, desired), repeat))
        times["Clarabel"].append(med(before, repeat // 4))
        times["solve"].append(med(lambda: solve_qp_dual(H, g, r, lows, 0), repeat))
    out = {k: statistics.median(v) for k, v in times.items()}
    return n_k, len(lows), steps, float(np.abs(got - want).max()), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=400)
    args = ap.parse_args()
    cases = per_call_cases()
    print("squeeze QP per call, median, warm, 0.2 s into the run [us]; |diff| = max difference of the components [N]")
    print(
        f"{'grasp':<22} {'n_k':>3} {'rows':>4} {'steps':>5} {'Clarabel':>9} {'compiled':>9} "
        f"{'ratio':>6} {'solve':>6} {'|diff|':>8}"
    )
    for name, sc in cases.items():
        n_k, m, steps, diff, t = case(sc, args.repeat)
        print(
            f"{name:<22} {n_k:>3} {m:>4} {steps:>5} {t['Clarabel']:>9.1f} {t['compiled']:>9.1f} "
            f"{t['Clarabel'] / t['compiled']:>6.1f} {t['solve']:>6.1f} {diff:>8.1e}",
            flush=True,
        )


if __name__ == "__main__":
    main()
