#!/usr/bin/env python
"""Every zeta component of several grasps moved in turn (issue: any planar
grasp in simulation): 1 cm for a position, 0.1 rad for an angle, over 1 s
(minimum jerk), point contact, a hand generated for each grasp. Prints a
markdown table of the final errors, the least normal force and the largest
slip; writes each run's outputs under out/grasp_table/.

    python scripts/grasp_table.py [--contact point|hydroelastic]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rolldrake.inputs.paths import MODELS
from rolldrake.simulation.plant.generated_hand import GeneratedHand
from rolldrake.simulation.runs.builders import make_meshcat
from rolldrake.simulation.runs.tracking import make_tracking_diagram, simulate_tracking, write_outputs
from rolldrake.simulation.scenario import Move, Scenario

CASES = [("disc3", 2), ("fig3c", 2), ("chain3", 2), ("disc3", 3), ("fig3c", 3)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--contact", default="point")
    ap.add_argument("--out", default="out/grasp_table")
    args = ap.parse_args()
    meshcat = make_meshcat()
    print(
        "| grasp | joints | move | final error, positions [mm] | final error, angles [mrad] | min normal force [N] | "
        "max slip [mm/s] | failure |"
    )
    print("|---|---|---|---|---|---|---|---|")
    worst = [0.0, 0.0]
    for grasp, joints in CASES:
        sc0 = Scenario(grasp=str(MODELS / "grasps" / f"{grasp}.yaml"), generated_hand=GeneratedHand(joints=joints))
        sc0.plant.contact_model = args.contact
        zeta = make_tracking_diagram(sc0, None).zeta
        for name in zeta:
            delta = 0.1 if name.endswith(".phi") else 0.01
            sc = Scenario(
                grasp=sc0.grasp, generated_hand=sc0.generated_hand, moves=[Move(name, delta, 0.0, 1.0)], plant=sc0.plant
            )
            meshcat.Delete()
            ts = make_tracking_diagram(sc, meshcat)
            r = simulate_tracking(ts, sc, progress=False)
            write_outputs(ts, sc, r, Path(args.out) / f"{grasp}-{joints}-{name}", meshcat)
            e = r.summary["final_error"]
            pos = max(abs(v) for k, v in e.items() if not k.endswith(".phi")) * 1e3
            ang = max([abs(v) for k, v in e.items() if k.endswith(".phi")] or [0.0]) * 1e3
            worst = [max(worst[0], pos), max(worst[1], ang)]
            s = r.summary
            print(
                f"| {grasp} | {joints} | {name} {delta:+g} | {pos:.3f} | {ang:.2f} | {s['min_normal_force']:.2f} | "
                f"{1e3 * s['max_slip_speed']:.2f} | {r.failure or 'none'} |",
                flush=True,
            )
    print(f"\nworst final error: {worst[0]:.3f} mm, {worst[1]:.2f} mrad")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
