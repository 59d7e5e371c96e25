"""The workspace check along a move of one zeta component (default: Fig. 6,
right.y from 0 to +15 mm, from the scenario's start): each finger's
singularity measure sigma_min(J_j) / rho_j and its contact's position on the
pad, against the threshold and the pad's ends (docs/decisions/workspace-check.md).

    python scripts/workspace_plot.py [--scenario FILE] [--zeta right.y] [--delta 0.015] [--out PNG]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402

from rolldrake.simulation.plant import workspace as ws  # noqa: E402
from rolldrake.simulation.plant.reach import reachable_limits  # noqa: E402
from rolldrake.simulation.runs.builders import add_plant_with_hand_and_objects, load_run_grasp  # noqa: E402
from rolldrake.simulation.scenario import Move, load_scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default=None)
    ap.add_argument("--zeta", default="right.y")
    ap.add_argument("--delta", type=float, default=0.015)
    ap.add_argument("--out", default="docs/img/workspace_fig6.png")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    grasp, report = load_run_grasp(sc)
    _, _, hand = add_plant_with_hand_and_objects(DiagramBuilder(), sc, grasp)
    zeta = report.motion.zeta
    zn = report.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    err = [sc.initial_error.get(z, 0.0) for z in zeta]
    moves = [Move(args.zeta, args.delta, 0.0, 1.0)]
    t, p_B = ws.motion_samples(grasp, zeta, zn, moves, 1.0, per_move=300, initial_error=err)
    rep = ws.measure(hand, grasp, t, p_B)
    settle = t.size - ws._move_times(moves, 1.0, 300).size
    x = np.array([ws.zeta_desired(zn, zeta, moves, tk)[zeta.index(args.zeta)] for tk in t]) - zn[zeta.index(args.zeta)]
    lo, hi, _, why_hi = reachable_limits(hand, grasp, zeta, zn, args.zeta, err)
    unit, scale = ("mrad", 1e3) if args.zeta.endswith(".phi") else ("mm", 1e3)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for f in rep.fingers:
        a.plot(scale * x[settle:], f.singular[settle:], label=f.name)
        (line,) = b.plot(scale * x[settle:], 1e3 * f.s[settle:], label=f.name)
    a.axhline(ws.SINGULAR_RATIO, color="k", ls="--", lw=1, label=f"threshold {ws.SINGULAR_RATIO:g}")
    pad = hand.fingers[0].pad
    for end in pad:
        b.axhline(1e3 * end, color="k", ls="--", lw=1)
    for ax in (a, b):
        ax.axvline(scale * sc.moves[0].delta if sc.moves else 0.0, color="0.5", lw=1)
        ax.axvline(scale * hi, color="r", lw=1)
        ax.set_xlabel(f"{args.zeta} moved by [{unit}]")
        ax.grid(alpha=0.3)
    a.set_ylabel("σ_min(J_j) / ρ_j")
    b.set_ylabel("contact point along the pad [mm]")
    a.set_title("singularity measure (grey: the scenario's move; red: the range's end)", fontsize=9)
    b.set_title(f"contact on the pad (dashed: the pad's ends; red: {why_hi})", fontsize=9)
    a.legend(fontsize=8)
    b.legend(fontsize=8)
    fig.suptitle(
        f"{Path(sc.source).name}: {args.zeta} alone, the others held, from the run's start (its initial_error)"
    )
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}; range {lo:+.4f} .. {hi:+.4f} ({why_hi})")


if __name__ == "__main__":
    main()
