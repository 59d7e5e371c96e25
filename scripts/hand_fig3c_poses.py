#!/usr/bin/env python
"""Print models/hand_fig3c.sdf: four finger.sdf fingers welded so that at
their nominal posture (0, -60 deg) the middle of each pad touches its Fig. 3(c)
disc. The poses are the earlier generator's fixed shape (`hand_design.bent_finger`) with a 60 deg bend
and a pad as long as the links (tests/test_grasps_sim.py checks it). Usage:
    python scripts/hand_fig3c_poses.py > models/hand_fig3c.sdf
"""

import numpy as np

from rolldrake.analysis import load_grasp
from rolldrake.inputs.paths import MODELS
from rolldrake.simulation.plant.hand_design import bent_finger


def main():
    grasp = load_grasp(MODELS / "grasps" / "fig3c.yaml")
    includes, welds = [], []
    for fc in grasp.finger_contacts:
        ob = grasp.objects[fc.object]
        d = bent_finger(fc.finger, ob.position + ob.radius * fc.direction, -fc.direction, 0.1, 0.1, 2, 60.0, False)
        yaw = np.angle(np.exp(1j * (d.a[0] - d.q[0])))
        includes.append(
            f"    <include>\n      <uri>package://rolldrake/finger.sdf</uri>\n      <name>{d.name}</name>\n"
            f"      <pose>{d.o[0][0]:.9f} {d.o[0][1]:.9f} 0 0 0 {yaw:.9f}</pose>\n    </include>"
        )
        welds.append(
            f'    <joint name="{d.name}_weld" type="fixed">\n      <parent>world</parent>\n      '
            f"<child>{d.name}::base</child>\n    </joint>"
        )
    print((MODELS / "hand_fig3c.sdf").read_text().split("<sdf")[0], end="")
    print('<sdf version="1.9">\n  <model name="hand">')
    print("\n".join(includes + welds))
    print("  </model>\n</sdf>")


if __name__ == "__main__":
    main()
