#!/usr/bin/env python
"""Print Table I of the paper from models/grasps/fig3a.yaml ... fig3d.yaml."""

from pathlib import Path

import rolldrake
from rolldrake.cli.analyze import format_table

GRASPS = Path(__file__).resolve().parents[1] / "models" / "grasps"


def main():
    rows = []
    for case in "abcd":
        d = rolldrake.analyze(rolldrake.load_grasp(GRASPS / f"fig3{case}.yaml")).to_dict()
        d["case"] = f"({case})"
        rows.append(d)
    print("TABLE I  RESULT OF CALCULATION (planar, Fig. 3)")
    print(format_table(rows, label=lambda d: d["case"]))


if __name__ == "__main__":
    main()
