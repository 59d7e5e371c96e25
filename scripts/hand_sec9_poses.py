#!/usr/bin/env python
"""Print models/hand_sec9.sdf: three finger_sec9.sdf fingers (links 40, 40 mm,
pad 30 mm) welded so that at their nominal posture (0, -30, -30 deg) the
middle of each pad touches its disc of models/grasps/sec9.yaml at the grasp's
contact angle, a few mm beyond the pad's middle (BEYOND). The poses are the hand
earlier generator's fixed shape (`hand_design.bent_finger`) with a 120 deg total bend. Usage:
    python scripts/hand_sec9_poses.py > models/hand_sec9.sdf
"""

import numpy as np

from rolldrake.analysis import load_grasp
from rolldrake.inputs.paths import MODELS
from rolldrake.simulation.plant.hand_design import bent_finger

LINK, PAD = 0.04, 0.03
# total bend 120 deg (fingers start folded) and how far each contact starts
# beyond the pad's middle [m]. f3 lifts the right disc, which rolls on its
# pad: the pad moves up about 2 cm while the contact slides 1 cm down along
# it, so f3's contact starts at 2/3 of the pad; f1's and f2's pads are moved
# away from the right disc's path (docs/decisions/experiment-eq28.md)
BEND = 120.0
BEYOND = {"f1": 0.005, "f2": 0.003, "f3": 0.005}

HEADER = """<?xml version="1.0"?>
<!-- The three-finger, three-joint hand of the Section IX experiment (Fig. 7):
     models/finger_sec9.sdf three times, bases welded to the world. With the
     discs of models/grasps/sec9.yaml at their nominal poses (centres
     (-0.01, 0) and (0.01, 0), radius 0.01 m), joint angles (0, -60, -60 deg)
     put each 30 mm pad tangent to
     its disc at 270 and 135 deg (left disc, f1 and f2, 20 and 18 mm along the pad)
     and 0 deg (right disc, f3, 20 mm along the pad: the right disc rolls 1 cm
     down the pad as it rises).
     The pads do not collide with each other (a collision filter group).
     Computed by scripts/hand_sec9_poses.py. -->
"""


def main():
    grasp = load_grasp(MODELS / "grasps" / "sec9.yaml")
    includes, welds = [], []
    for fc in grasp.finger_contacts:
        ob = grasp.objects[fc.object]
        beyond = BEYOND[fc.finger]
        n = -fc.direction
        e = np.array([n[1], -n[0]])  # along the pad
        d = bent_finger(fc.finger, ob.position + ob.radius * fc.direction - beyond * e, n, LINK, PAD, 3, BEND, False)
        yaw = np.angle(np.exp(1j * (d.a[0] - d.q[0])))
        includes.append(
            f"    <include>\n      <uri>package://rolldrake/finger_sec9.sdf</uri>\n      <name>{d.name}</name>\n"
            f"      <pose>{d.o[0][0]:.9f} {d.o[0][1]:.9f} 0 0 0 {yaw:.9f}</pose>\n    </include>"
        )
        welds.append(
            f'    <joint name="{d.name}_weld" type="fixed">\n      <parent>world</parent>\n      '
            f"<child>{d.name}::base</child>\n    </joint>"
        )
    print(HEADER, end="")
    print('<sdf version="1.9">\n  <model name="hand">')
    print("\n".join(includes + welds))
    # the pads never meet (8.6 mm apart at the start), but their boxes' bounding
    # volumes do, which hydroelastic contact refuses between two rigid pads
    members = "".join(f"\n      <drake:member>{fc.finger}::link3</drake:member>" for fc in grasp.finger_contacts)
    print(
        f'    <drake:collision_filter_group name="pads">{members}\n      '
        "<drake:ignored_collision_filter_group>pads</drake:ignored_collision_filter_group>\n"
        "    </drake:collision_filter_group>"
    )
    print("  </model>\n</sdf>")


if __name__ == "__main__":
    main()
