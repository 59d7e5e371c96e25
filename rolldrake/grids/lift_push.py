"""Section X's sufficient condition tested as stated: a grid of prescribed
horizontal pushes (`runs.lift_push.push_cell`) over the two finger contact
heights (below and above the objects' contact line, each finger on its own),
friction and the discs' radius ratio, on the project's Dask engine
(`rolldrake.grids.cluster`, as the constant-torque sweep `lift_sweep`).

`verdict` judges the rule's *sufficiency* only where it makes a claim (both
finger contacts below the line: did the discs rise, and did they move as
eq. 6 says), and reports the cells outside the claim without a verdict;
`plot_push` draws the grid."""

from __future__ import annotations

import itertools

#: Finger contact heights above the objects' contact line [radii of the left disc].
DEFAULT_HEIGHTS = (0.3, 0.15, 0.05, -0.05, -0.15, -0.3, -0.5)
DEFAULT_FRICTIONS = (0.2, 0.5, 1.0)
#: R2 / R1: equal discs and two unequal pairs.
DEFAULT_RATIOS = (1.0, 0.7, 0.5)


def build_push_grid(heights=DEFAULT_HEIGHTS, frictions=DEFAULT_FRICTIONS, ratios=DEFAULT_RATIOS, scenario=None):
    """One cell per (ratio, friction, h1, h2): every pair of heights, the two fingers independent."""
    return [
        {"h1": float(a), "h2": float(b), "friction": float(mu), "ratio": float(r), "scenario": scenario}
        for r, mu, a, b in itertools.product(ratios, frictions, heights, heights)
    ]


def run_push_cells(cells, scheduler=None, workers=2, progress=False) -> list[dict]:
    """Every cell's row in cell order (a failed cell: its one-line error in `failure`)."""
    from rolldrake.grids import cluster
    from rolldrake.simulation.runs.lift_push import push_cell

    with cluster.dask_client(scheduler, workers) as client:
        results, _ = cluster.run_cells(cells, push_cell, client, progress=progress, label="push runs")
    return [
        r.value
        if r is not None and r.ok
        else {k: v for k, v in cells[k].items() if k != "scenario"}
        | {"failure": f"error: {r.error}" if r is not None else "interrupted"}
        for k, r in enumerate(results)
    ]


def verdict(rows: list[dict]) -> dict:
    """Inside the claim (rule: both contacts below the line): how many cells
    ran, rose, moved in eq. 6's direction, rolled / slid. Outside it: counts
    only (no verdict), and how often eq. 6 said lift there."""
    ran = [r for r in rows if "rose" in r]
    inside = [r for r in ran if r["rule"]]
    outside = [r for r in ran if not r["rule"]]

    def count(group, key, value=True):
        return sum(1 for r in group if r.get(key) is value)

    def by_ratio(group):
        return {
            str(q): {
                "cells": sum(1 for r in group if r["ratio"] == q),
                "rose": count([r for r in group if r["ratio"] == q], "rose"),
            }
            for q in sorted({r["ratio"] for r in group})
        }

    return {
        "cells": len(rows),
        "cells_run": len(ran),
        "infeasible_starts": sum(1 for r in rows if str(r.get("failure", "")).startswith("infeasible")),
        "failed": sum(1 for r in rows if str(r.get("failure", "")).startswith(("error", "interrupted"))),
        "diverged": sum(1 for r in ran if r.get("failure")),
        "inside_claim": {
            "cells": len(inside),
            "rose": count(inside, "rose"),
            "did_not_rise": len(inside) - count(inside, "rose"),
            "eq6_direction_met": count(inside, "eq6_direction_met"),
            "rolled": count(inside, "rolled"),
            "slid": count(inside, "rolled", False),
            "rolled_and_rose": sum(1 for r in inside if r.get("rolled") is True and r["rose"]),
            "slid_and_rose": sum(1 for r in inside if r.get("rolled") is False and r["rose"]),
            "not_risen_slid": sum(1 for r in inside if r.get("rolled") is False and not r["rose"]),
            "by_ratio": by_ratio(inside),
            "not_risen": [{k: r[k] for k in ("h1", "h2", "friction", "ratio")} for r in inside if not r["rose"]],
        },
        "outside_claim": {
            "cells": len(outside),
            "rose": count(outside, "rose"),
            "eq6_says_lift": count(outside, "eq6_lifts"),
            "eq6_says_lift_and_rose": sum(1 for r in outside if r["eq6_lifts"] and r["rose"]),
            "eq6_direction_met": count(outside, "eq6_direction_met"),
            "eq6_says_down": count(outside, "eq6_lifts", False),
            "eq6_says_down_and_did_not_rise": sum(1 for r in outside if r["eq6_lifts"] is False and not r["rose"]),
            "eq6_singular": count(outside, "eq6_singular"),
        },
    }


def plot_push(rows: list[dict], path, title: str = "") -> None:
    """One panel per (ratio, friction): h2 against h1; each cell marked rose /
    did not rise, filled where eq. 6 said lift, a cross where the discs slid;
    the rule's quadrant (both below the line) shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    ratios = sorted({r["ratio"] for r in rows}, reverse=True)
    mus = sorted({r["friction"] for r in rows})
    fig, axes = plt.subplots(
        len(ratios), len(mus), figsize=(3.4 * len(mus), 3.2 * len(ratios) + 0.8), sharex=True, sharey=True,
        constrained_layout=True, squeeze=False,
    )  # fmt: skip
    hs = sorted({r["h1"] for r in rows})
    lo, hi = min(hs) - 0.08, max(hs) + 0.08
    for i, q in enumerate(ratios):
        for j, mu in enumerate(mus):
            ax = axes[i][j]
            ax.fill_between([lo, 0], lo, 0, color="tab:green", alpha=0.08, lw=0)
            ax.axvline(0, color="k", lw=0.8, ls="--")
            ax.axhline(0, color="k", lw=0.8, ls="--")
            for r in (r for r in rows if r["ratio"] == q and r["friction"] == mu):
                x, y = r["h1"], r["h2"]
                if "rose" not in r:
                    ax.plot(x, y, "x", color="0.6", ms=5)
                    continue
                col = "tab:blue" if r["rose"] else "tab:red"
                mark = "D" if r.get("eq6_singular") else "o" if r["rose"] else "s"
                ax.plot(x, y, mark, ms=8, mec=col, mfc=col if r["eq6_lifts"] else "w", mew=1.5)
                if r.get("rolled") is False:
                    ax.plot(x, y, "+", color="k", ms=7, mew=1.2)
            ax.set_xlim(lo, hi)
            ax.set_ylim(lo, hi)
            ax.set_title(f"R2/R1 = {q:g}, friction {mu:g}", fontsize=9)
            ax.grid(alpha=0.3)
            if i == len(ratios) - 1:
                ax.set_xlabel("left contact height h1 [R1]")
            if j == 0:
                ax.set_ylabel("right contact height h2 [R1]")
    handles = [
        Line2D([], [], ls="", marker="o", mec="tab:blue", mfc="tab:blue", label="rose (eq. 6: lift)"),
        Line2D([], [], ls="", marker="o", mec="tab:blue", mfc="w", label="rose (eq. 6: no lift)"),
        Line2D([], [], ls="", marker="s", mec="tab:red", mfc="w", label="did not rise (eq. 6: no lift)"),
        Line2D([], [], ls="", marker="s", mec="tab:red", mfc="tab:red", label="did not rise (eq. 6: lift)"),
        Line2D([], [], ls="", marker="D", mec="tab:red", mfc="w", label="eq. 6 singular (P1, Q, P2 in line)"),
        Line2D([], [], ls="", marker="+", color="k", label="slid while rising"),
        Line2D([], [], ls="", marker="x", color="0.6", label="infeasible start"),
        Line2D(
            [], [], ls="", marker="s", mfc="tab:green", mec="none", alpha=0.3, ms=10, label="rule: lift (both below)"
        ),
    ]
    fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncol=4)
    fig.suptitle(title or "Prescribed horizontal push (Section X's rule): did the discs rise?")
    fig.savefig(path, dpi=90)
    plt.close(fig)
