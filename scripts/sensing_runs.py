#!/usr/bin/env python
"""The Fig. 6 run and the Section IX experiment with zeta sensed from the joints,
for docs/data/sensing.json (rendered by scripts/gen_docs.py into docs/generated/sensing_table.md,
shown on docs/decisions/zeta-sensing.md).

    python scripts/sensing_runs.py [--duration 60] [--out out/sensing] [--only NAME ...] [--reuse]

Each run is the command line's (`rolldrake track`, `rolldrake experiment` with --sensing, --contact,
--duration; the unprojected estimator through a copy of the scenario file with `joint_projection:
false`; `camera` with the scenario's default camera), one at a time; its log.npz and summary.json
stay in OUT/NAME. From each log: the true zeta error and the estimate's drift (|p_B_hat - p_B| per
object, position and angle) at t = 1 s and at the end, and the largest drift. --reuse reads the
outputs already in OUT instead of running.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = {
    "fig6": ("track", ROOT / "models/scenarios/fig6.yaml"),
    "sec9": ("experiment", ROOT / "models/scenarios/sec9.yaml"),
}
#: (name, scenario, contact, sensing); sensing "joints, unprojected" runs through a scenario copy
RUNS = [
    (f"{sc}_{contact}_{tag}", sc, contact, sensing)
    for contact in ("point", "hydroelastic")
    for tag, sensing in (
        ("joints", "joints"),
        ("unprojected", "joints, unprojected"),
        ("state", "state"),
        ("camera", "camera"),
    )
    for sc in ("fig6", "sec9")
]


def command(name, scenario, contact, sensing, duration, out: Path) -> list[str]:
    sub, path = SCENARIOS[scenario]
    if sensing == "joints, unprojected":
        copy = out / f"{name}.yaml"
        copy.write_text(path.read_text() + "\nsensing: joints\njoint_projection: false\n")
        path, flag = copy, []
    else:
        flag = ["--sensing", sensing]
    return [sys.executable, "-m", "rolldrake", sub, "--scenario", str(path), "--contact", contact,
            "--duration", f"{duration:g}", "--out", str(out / name), *flag]  # fmt: skip


def at(log, t: float) -> dict:
    """The true zeta error and the drift at the sample nearest t."""
    k = int(np.argmin(np.abs(log["t"] - t)))
    err = log["zeta"][k] - log["zeta_d"][k]
    names = [str(z) for z in log["zeta_names"]]
    return {
        "t": float(log["t"][k]),
        "error": {z: float(e) for z, e in zip(names, err)},
        "drift": [float(x) for x in log["drift"][k]],
        "drift_angle": [float(x) for x in log["drift_angle"][k]],
    }


def row(name, scenario, contact, sensing, out: Path, wall: float | None) -> dict:
    d = out / name
    s = json.loads((d / "summary.json").read_text())
    log = dict(np.load(d / "log.npz"))
    return {
        "name": name,
        "scenario": scenario,
        "contact": contact,
        "sensing": sensing,
        "t_end": s["t_end"],
        "failure": s["failure"],
        "failure_kind": s["failure_kind"],
        "at_1s": at(log, 1.0),
        "at_end": at(log, s["t_end"]),
        "drift_max": list(s["drift_max"].values()),
        "drift_angle_max": list(s["drift_angle_max"].values()),
        "wall_time": wall if wall is not None else s["wall_time"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--out", default=str(ROOT / "out" / "sensing"))
    ap.add_argument("--data", default=str(ROOT / "docs" / "data" / "sensing.json"))
    ap.add_argument("--only", nargs="*", help="run only these names (the others are read back with --reuse)")
    ap.add_argument("--reuse", action="store_true", help="read the outputs in OUT, run nothing")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = os.environ | {"PYTHONPATH": str(ROOT)}
    rows = []
    for name, scenario, contact, sensing in RUNS:
        wall = None
        if not args.reuse and (not args.only or name in args.only):
            cmd = command(name, scenario, contact, sensing, args.duration, out)
            print(" ".join(cmd[1:]), flush=True)
            t0 = time.perf_counter()
            subprocess.run(cmd, env=env, cwd=ROOT, check=False)  # a failing run (exit 1) keeps its outputs
            wall = time.perf_counter() - t0
        if (out / name / "summary.json").exists():
            rows.append(row(name, scenario, contact, sensing, out, wall))
    data = {
        "date": datetime.date.today().isoformat(),
        "measured_with": f"python scripts/sensing_runs.py --duration {args.duration:g}",
        "duration": args.duration,
        "rows": rows,
    }
    Path(args.data).write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.data} ({len(rows)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
