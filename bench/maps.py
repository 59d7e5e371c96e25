#!/usr/bin/env python
"""Benchmark: condition-map throughput on Dask.

Run by hand:  python bench/maps.py [--cells 100000] [--repeat 3]

1. `rolldrake map` on a Table I (c) map of --cells cells (finger 1's angle x
   finger 3's angle x friction), as a command, wall time from start to exit
   (start-up of the local cluster and of its workers included);
2. the same map on warm clusters (started, workers imported and compiled)
   of 1 and 2 workers, interleaved, medians: throughput without start-up and
   the speed-up of two workers over one.
Prints the machine's load (uptime) before and after: it is shared.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def spec_for(cells: int) -> dict:
    side = math.ceil((cells / 10) ** 0.5)
    return {
        "grasp": str(ROOT / "models" / "grasps" / "fig3c.yaml"),
        "vary": {
            "finger_contacts[0].angle_deg": {"from": 150, "to": 300, "steps": side},
            "friction": {"from": 0.02, "to": 1.0, "steps": side},
            "finger_contacts[2].angle_deg": {"from": 20, "to": 70, "steps": 10},
        },
    }


def load() -> str:
    return os.getloadavg().__repr__()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from distributed import Client, LocalCluster

    from rolldrake.grids.maps import load_map_spec, run_map

    tmp = Path(tempfile.mkdtemp())
    spec_path = tmp / "bench_map.yaml"
    spec_path.write_text(yaml.safe_dump(spec_for(args.cells), sort_keys=False))
    spec = load_map_spec(spec_path)
    print(f"load average before: {load()}  (2-core machine, shared)")
    print(f"map: Table I (c), {spec.size} cells ({' x '.join(map(str, spec.shape))})")

    walls = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-m", "rolldrake", "map", str(spec_path), "--out", str(tmp / "out"), "--no-plot"],
            capture_output=True,
            text=True,
        )
        walls.append(time.perf_counter() - t0)
        assert out.returncode == 0, out.stderr
    w = statistics.median(walls)
    print(
        f"rolldrake map (2 workers, start-up and writing map.csv included): median {w:.1f} s "
        f"(runs {', '.join(f'{x:.1f}' for x in walls)}), {spec.size / w:,.0f} cells/s"
    )

    clusters = {
        n: LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) for n in (1, 2)
    }
    clients = {n: Client(c) for n, c in clusters.items()}
    warm = load_map_spec(spec_path)
    warm.axes[2].values = warm.axes[2].values[:1]
    for cl in clients.values():
        run_map(warm, client=cl, progress=False)  # imports and numba caches loaded in every worker
    times = {1: [], 2: []}
    for _ in range(args.repeat):
        for n in (1, 2):
            run = run_map(spec, client=clients[n], progress=False)
            times[n].append(run.wall)
    t1, t2 = statistics.median(times[1]), statistics.median(times[2])
    for n, t in ((1, t1), (2, t2)):
        print(
            f"warm cluster, {n} worker{'s' if n > 1 else ''}: median {t:.2f} s "
            f"({', '.join(f'{x:.2f}' for x in times[n])}), "
            f"{spec.size / t:,.0f} cells/s"
        )
    print(f"speed-up of 2 workers over 1: {t1 / t2:.2f}x")
    for c in clients.values():
        c.close()
    for c in clusters.values():
        c.close()
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
