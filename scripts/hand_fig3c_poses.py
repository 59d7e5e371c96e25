#!/usr/bin/env python
"""Compute the finger base poses of models/hand_fig3c.sdf and print the file.

Each finger touches its disc (Fig. 3(c) angles) with the middle of its pad
(s = 0.05 m along link 2) at joint angles (0, -60 deg); the pad's outward
normal (+y of link 2) points at the disc centre. Usage:
    python scripts/hand_fig3c_poses.py > models/hand_fig3c.sdf
"""

import numpy as np

R, L1, S, Q2 = 0.1, 0.1, 0.05, np.radians(-60.0)
DISCS = {"left": np.array([-0.1, 0.0]), "right": np.array([0.1, 0.0])}
FINGERS = [("f1", "left", 225.0), ("f2", "left", 135.0), ("f3", "right", 45.0), ("f4", "right", -45.0)]


def e(a):
    return np.array([np.cos(a), np.sin(a)])


def main():
    includes, welds = [], []
    for name, obj, deg in FINGERS:
        u = e(np.radians(deg))
        P, n = DISCS[obj] + R * u, -u
        psi = np.arctan2(n[1], n[0]) - np.pi / 2  # link 2 x axis; its +y is n
        o2 = P - S * e(psi)
        yaw = psi - Q2  # link 1 angle = base yaw (q1 = 0)
        o1 = o2 - L1 * e(yaw)
        includes.append(
            f"    <include>\n      <uri>package://rolldrake/finger.sdf</uri>\n      <name>{name}</name>\n"
            f"      <pose>{o1[0]:.9f} {o1[1]:.9f} 0 0 0 {yaw:.9f}</pose>\n    </include>"
        )
        welds.append(
            f'    <joint name="{name}_weld" type="fixed">\n      <parent>world</parent>\n'
            f"      <child>{name}::base</child>\n    </joint>"
        )
    print(open(__file__.replace("hand_fig3c_poses.py", "../models/hand_fig3c.sdf")).read().split("<sdf")[0], end="")
    print('<sdf version="1.9">\n  <model name="hand">')
    print("\n".join(includes + welds))
    print("  </model>\n</sdf>")


if __name__ == "__main__":
    main()
