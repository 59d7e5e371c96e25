#!/usr/bin/env python
"""Condition 3 at speed: the spinning pair's rows (rolldrake.simulation.validation.at_speed)
written to docs/data/at_speed.json, and its curves to docs/img/at_speed.png.

    python scripts/at_speed.py

scripts/gen_docs.py renders the JSON as docs/generated/at_speed.md."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rolldrake.simulation.validation import at_speed

    duration = 0.1
    rows, curves = at_speed.at_speed_rows(duration)
    doc = {
        "generated_by": "scripts/at_speed.py",
        "duration_s": duration,
        "time_step_s": at_speed.TIME_STEP,
        "squeeze_N": at_speed.SQUEEZE,
        "radius_m": at_speed.RADIUS,
        "mass_kg": at_speed.MASS,
        "omega_star": at_speed.critical_speed(),
        "rows": [dataclasses.asdict(r) for r in rows],
        "largest_gap_m": {k: float(max(v["gap"])) for k, v in curves.items()},
    }
    (ROOT / "docs" / "data" / "at_speed.json").write_text(json.dumps(doc, indent=2) + "\n")
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for k, v in curves.items():
        ax1.plot(v["t"], 1e3 * v["gap"], label=k)
        ax2.plot(v["t"], v["force"], label=k)
    ax1.axhline(1e3 * at_speed.GAP_LEFT, color="k", lw=0.8, ls=":", label="contact left above")
    ax1.set_ylabel("|c_l - c_r| - 2R [mm]")
    ax1.legend()
    ax2.axhline(
        at_speed.SQUEEZE - at_speed.MASS * at_speed.RADIUS * (0.8 * at_speed.critical_speed()) ** 2,
        color="k",
        lw=0.8,
        ls="--",
        label="eq. 11 at 0.8 Omega*",
    )
    ax2.set_ylabel("object contact force [N]")
    ax2.set_xlabel("t [s]")
    ax2.legend()
    fig.suptitle("Two discs squeezed with 1 N, spinning (Drake, point contact)")
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "img" / "at_speed.png", dpi=100)
    print("wrote docs/data/at_speed.json, docs/img/at_speed.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
