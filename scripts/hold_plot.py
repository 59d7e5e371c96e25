"""The long hold's errors and forces (docs/decisions/internal-force-command.md): |zeta - zeta_d| per component
(mm, mrad; log scale) and the normal force of every contact against time,
one column per run directory written by `rolldrake track`.

    python scripts/hold_plot.py out/before out/hold_point out/hold_hydro --labels before after after \
        --out docs/img/hold_errors.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, default=Path("hold_errors.png"))
    ap.add_argument("--labels", nargs="*", default=[], help="a title line per run")
    args = ap.parse_args()
    fig, axes = plt.subplots(2, len(args.runs), figsize=(6 * len(args.runs), 6.5), squeeze=False, sharex=True)
    for col, run in enumerate(args.runs):
        log, summary = np.load(run / "log.npz"), json.loads((run / "summary.json").read_text())
        t = log["t"]
        ax = axes[0, col]
        for i, name in enumerate(log["zeta_names"]):
            scale, unit = (1e3, "mrad") if name.endswith(".phi") else (1e3, "mm")
            ax.semilogy(
                t, np.abs(log["zeta"][:, i] - log["zeta_d"][:, i]) * scale + 1e-9, lw=0.8, label=f"{name} [{unit}]"
            )
        ax.axhline(1.0, color="k", ls="--", lw=0.8, label="1 mm / 1 mrad")
        ax.set_ylim(1e-6, 1e2)
        fail = summary["failure"] or "every contact kept"
        label = f"{args.labels[col]}: " if col < len(args.labels) else ""
        ax.set_title(f"{label}{summary['contact_model']} contact, t_end = {summary['t_end']:.1f} s\n{fail}", fontsize=9)
        ax.set_ylabel("|zeta - zeta_d|")
        ax.legend(fontsize=7, loc="upper right", ncol=2)
        ax = axes[1, col]
        for k, name in enumerate(log["contact_names"]):
            ax.plot(t, log["f_normal"][:, k], lw=0.8, label=name)
        ax.set_ylim(0, None)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("normal force [N]")
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
