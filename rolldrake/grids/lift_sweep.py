"""The paper's Section X rule put to the test: a grid of lift runs over the
finger contact angle (contact height from well below to above the objects'
contact line), the friction coefficient and the torque level.

`lift_cell(params) -> dict` is one pure cell (a short lift run, its verdict
and the rule's prediction); `build_grid` makes the cells; `run_cells` runs
them on the project's Dask engine (`rolldrake.grids.cluster`: a local cluster, or a
running scheduler's address); `agreement` and `plot_sweep` judge and draw."""

import csv
import itertools
import math
import time

#: Columns of sweep.csv, in order.
COLUMNS = (
    "alpha_deg", "contact_height", "friction", "push_force", "contact_model", "condition", "eq6_vy",
    "predicted", "lifted", "rise_left", "rise_right", "off_table", "at_rest", "rolled_opposite", "lift_off_time",
    "max_slip_speed", "rolled", "slip_p90_rise", "slid_share", "links_touching", "failure", "wall_time",
)  # fmt: skip

#: The default grid: contact angles on the left disc [deg] (225 = the Fig. 3(a) file; below 180 the
#: contact is above the line), coefficients of friction, and torque levels given as the force [N] with
#: which the constant torques press each distal link along its contact normal at the start (J^T f).
DEFAULT_ANGLES = (150.0, 160.0, 170.0, 175.0, 185.0, 190.0, 200.0, 210.0, 220.0, 225.0, 230.0)
DEFAULT_FRICTIONS = (0.2, 0.4, 0.8, 1.2)
DEFAULT_PUSH_FORCES = (2.5, 5.0, 10.0)


def build_grid(
    angles=DEFAULT_ANGLES,
    frictions=DEFAULT_FRICTIONS,
    push_forces=DEFAULT_PUSH_FORCES,
    contact_model: str = "point",
    duration: float = 1.0,
    scenario: str | None = None,
) -> list[dict]:
    """One parameter dict per cell (the full product, angles outermost)."""
    return [
        {
            "alpha_deg": float(a),
            "friction": float(mu),
            "push_force": float(s),
            "contact_model": contact_model,
            "duration": float(duration),
            "scenario": scenario,
        }
        for a, mu, s in itertools.product(angles, frictions, push_forces)
    ]


def lift_cell(params: dict) -> dict:
    """One lift run of the grid and the rule's prediction, as a flat row.
    `condition`: the paper's rule (the finger contacts lower than the line
    through the objects' contact); `eq6_vy`: the discs' upward speed per unit
    inward push from eq. 6 (analysis.lift.horizontal_push); `lifted`: the
    run's verdict (both discs at least `lift_threshold` radii up, off the
    table and at rest at the end). A start the fingers cannot take is a row
    with `failure` = 'infeasible start: ...' and `lifted` empty."""
    from rolldrake.analysis.lift import horizontal_push, symmetric_fig3a
    from rolldrake.simulation.runs.lift import lift_grasp, load_lift_scenario, make_lift_diagram, simulate_lift
    from rolldrake.simulation.runs.lift_push import rolled_or_slid
    from rolldrake.simulation.scenario import ScenarioError

    sc = load_lift_scenario(params.get("scenario"))
    sc.plant.contact_model = params.get("contact_model", "point")
    sc.duration = float(params.get("duration", sc.duration))
    alpha, mu, force = float(params["alpha_deg"]), float(params["friction"]), float(params["push_force"])
    g = lift_grasp(sc)
    o = g.objects[0]
    push = horizontal_push(symmetric_fig3a(alpha, o.radius, o.mass, mu))
    row = {
        "alpha_deg": alpha,
        "contact_height": contact_height(alpha),
        "friction": mu,
        "push_force": force,
        "contact_model": sc.plant.contact_model,
        "condition": push.rule_lifts,
        "eq6_vy": float(push.pdot_B[0, 1] / push.speed),
        "vertical_push": vertical_push(alpha, force),
        "weight": o.mass * abs(sc.gravity[1]),
    }
    row["predicted"] = predicted(row)
    wall0 = time.perf_counter()
    try:
        ls = make_lift_diagram(sc, alpha_deg=alpha, friction=mu, push_force=force)
    except ScenarioError as e:
        return (
            row
            | {k: None for k in COLUMNS if k not in row}
            | {"failure": f"infeasible start: {str(e).split('deg: ', 1)[-1]}", "wall_time": 0.0}
        )
    result = simulate_lift(ls, sc)
    s, log = result.summary, result.log
    grip = [k for k, nm in enumerate(log["contact_names"]) if not str(nm).startswith("table-")]
    slide = rolled_or_slid(log["t"], log["v_B"], log["slip_speed"][:, grip]) if len(log["t"]) > 1 else {}
    touching = sorted({nm.split("-")[0].split(".")[1] for nm in s.get("final_contacts", {}) if nm.startswith("f1.")})
    return row | {
        "lifted": bool(s.get("equilibrium", False)),
        "rise_left": s.get("rise_in_radii", {}).get(g.objects[0].name),
        "rise_right": s.get("rise_in_radii", {}).get(g.objects[1].name),
        "off_table": s.get("off_table"),
        "at_rest": s.get("at_rest"),
        "rolled_opposite": s.get("rolled_opposite"),
        "lift_off_time": s.get("lift_off_time"),
        "max_slip_speed": s.get("max_slip_speed"),
        "rolled": slide.get("rolled"),
        "slip_p90_rise": slide.get("slip_p90_rise"),
        "slid_share": slide.get("slid_share"),
        "links_touching": "+".join(touching),
        "torques": " ".join(f"{x:.3f}" for x in ls.tau[: len(ls.tau) // 2]),
        "failure": s.get("failure") or "",
        "wall_time": time.perf_counter() - wall0,
    }


def vertical_push(alpha_deg: float, force: float) -> float:
    """The upward part [N] of the push `force` along the inward contact normal -(cos alpha, sin alpha)."""
    return -force * math.sin(math.radians(alpha_deg))


def predicted(row: dict) -> bool:
    """The sweep's prediction: the rule (contacts below the line) and the statics of the push at the
    start, its vertical part exceeding the disc's weight (the disc-disc force is horizontal for level
    discs and, by the mirror symmetry, carries no vertical friction)."""
    return bool(row["condition"] and row["vertical_push"] > row["weight"])


def contact_height(alpha_deg: float) -> float:
    """The finger contact's height above the objects' contact line [radii] at contact angle alpha."""
    return math.sin(math.radians(alpha_deg))


def run_cells(cells: list[dict], scheduler: str | None = None, workers: int = 2, progress: bool = False) -> list[dict]:
    """Every cell's row, in the cells' order, on the project's Dask engine
    (`cluster.dask_client`, `cluster.run_cells`). A failed cell is a row with
    its one-line error in `failure`; a scheduler that cannot be reached is a
    ClusterError (bad input, one line); after Ctrl-C the cells not run are
    rows with `failure: interrupted`."""
    from rolldrake.grids import cluster

    with cluster.dask_client(scheduler, workers) as client:
        results, _ = cluster.run_cells(cells, lift_cell, client, progress=progress, label="lift runs")
    return [
        r.value
        if r is not None and r.ok
        else dict(cells[k])
        | {"contact_height": contact_height(cells[k]["alpha_deg"])}
        | {"failure": f"error: {r.error}" if r is not None else "interrupted"}
        for k, r in enumerate(results)
    ]


def write_csv(rows: list[dict], path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})


def agreement(rows: list[dict]) -> dict:
    """How the rule (condition) compares with the runs (lifted), over the
    cells that started: counts, the agreement fraction, and the cells where
    the rule was wrong, grouped by what went wrong."""
    ran = [r for r in rows if r.get("lifted") is not None]
    not_run = sum(1 for r in rows if r.get("failure") == "interrupted")
    tp = sum(1 for r in ran if r["condition"] and r["lifted"])
    fn = [r for r in ran if not r["condition"] and r["lifted"]]
    fp = [r for r in ran if r["condition"] and not r["lifted"]]
    tn = sum(1 for r in ran if not r["condition"] and not r["lifted"])

    def why(r):
        if r.get("failure"):
            return "diverged"
        if min(r.get("rise_left") or 0, r.get("rise_right") or 0) < -0.5:
            return "fell (off the table's edge)"
        if not r.get("off_table") and max(r.get("rise_left") or 0, r.get("rise_right") or 0) < 0.05:
            return "did not leave the table"
        if not r.get("at_rest"):
            return "not at rest"
        return "rose less than the threshold"

    reasons: dict[str, int] = {}
    for r in fp:
        reasons[why(r)] = reasons.get(why(r), 0) + 1

    def by(key, group):
        """How many rows of `group` have each value of `key`."""
        return {str(v): sum(1 for r in group if r[key] == v) for v in sorted({r[key] for r in group})}

    pred = [r for r in ran if r.get("predicted") is not None]
    pa = {
        f"predicted_{'lift' if p else 'no_lift'}_{'lifted' if q else 'not_lifted'}": sum(
            1 for r in pred if r["predicted"] is p and bool(r["lifted"]) is q
        )
        for p in (True, False)
        for q in (True, False)
    }
    rolled = {
        f"{g}_{k}": sum(1 for r in ran if bool(r["lifted"]) is (g == "lifted") and r.get("rolled") is v)
        for g in ("lifted", "not_lifted")
        for k, v in (("rolled", True), ("slid", False), ("no_rise", None))
    }
    return {
        "cells": len(rows),
        "cells_run": len(ran),
        "prediction": pa
        | {
            "cells": len(pred),
            "agree": pa["predicted_lift_lifted"] + pa["predicted_no_lift_not_lifted"],
            "agreement": (pa["predicted_lift_lifted"] + pa["predicted_no_lift_not_lifted"]) / len(pred)
            if pred
            else None,
        },
        "rolled_or_slid": rolled,
        "infeasible_starts": len(rows) - len(ran) - not_run,
        "cells_not_run": not_run,
        "rule_lift_and_lifted": tp,
        "rule_lift_not_lifted": len(fp),
        "rule_no_lift_but_lifted": len(fn),
        "rule_no_lift_not_lifted": tn,
        "agreement": (tp + tn) / len(ran) if ran else None,
        "rule_lift_success_rate": tp / (tp + len(fp)) if tp + len(fp) else None,
        "failures_of_the_rule": {
            "predicted_lift_but_not_lifted": {
                "count": len(fp),
                "why": reasons,
                "by_friction": by("friction", fp) if fp else {},
                "by_push_force": by("push_force", fp) if fp else {},
                "by_alpha_deg": by("alpha_deg", fp) if fp else {},
            },
            "predicted_no_lift_but_lifted": {
                "count": len(fn),
                "cells": [{k: r[k] for k in ("alpha_deg", "friction", "push_force")} for r in fn],
            },
        },
    }


def plot_sweep(rows: list[dict], path, title: str = "") -> None:
    """Panels per torque level: friction against contact height, each cell
    marked lifted / not lifted / infeasible start / not run; the rule's boundary (the
    objects' contact line) dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scales = sorted({r["push_force"] for r in rows})
    fig, axes = plt.subplots(
        1, len(scales), figsize=(4.6 * len(scales), 4.8), sharey=True, constrained_layout=True, squeeze=False
    )
    for ax, s in zip(axes[0], scales):
        cell = [r for r in rows if r["push_force"] == s]
        for r in cell:
            h, mu = r["contact_height"], r["friction"]
            if r.get("failure") == "interrupted":
                ax.plot(h, mu, "o", mfc="none", mec="0.75", ms=5)
                continue
            if r.get("lifted") is None:
                ax.plot(h, mu, "x", color="0.6", ms=7)
                continue
            ok = r["lifted"]
            agree = ok == r["condition"]
            ax.plot(
                h,
                mu,
                "o" if ok else "s",
                ms=10,
                mfc="tab:green" if ok else "tab:red",
                mec="k" if agree else "tab:purple",
                mew=0.8 if agree else 2.5,
            )
            if r.get("rolled") is False:
                ax.plot(h, mu, "+", color="k", ms=8, mew=1.3)
            if r.get("predicted") is not None and r["predicted"] != ok:
                ax.plot(h + 0.035, mu - 0.05, "v", color="tab:orange", ms=6)
            rise = min(r.get("rise_left") or 0.0, r.get("rise_right") or 0.0)
            ax.annotate(f"{rise:.1f}", (h, mu), textcoords="offset points", xytext=(0, 8), ha="center", fontsize=6)
        ax.axvline(0.0, color="k", ls="--", lw=1)
        ax.text(
            -0.03,
            0.77,
            "rule: lift",
            ha="right",
            va="center",
            fontsize=8,
            transform=ax.get_xaxis_transform(),
            bbox={"fc": "w", "ec": "none"},
        )
        ax.text(
            0.03,
            0.77,
            "rule: no lift",
            ha="left",
            va="center",
            fontsize=8,
            transform=ax.get_xaxis_transform(),
            bbox={"fc": "w", "ec": "none"},
        )
        ax.set_title(f"torques pressing with {s:g} N at the start")
        ax.set_xlabel("finger contact height above the objects' contact line [radii]")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("friction coefficient")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker="o", mfc="tab:green", mec="k", label="lifted (equilibrium)"),
        Line2D([], [], ls="", marker="s", mfc="tab:red", mec="k", label="not lifted"),
        Line2D([], [], ls="", marker="s", mfc="w", mec="tab:purple", mew=2.5, label="rule wrong"),
        Line2D([], [], ls="", marker="v", color="tab:orange", label="statics prediction wrong"),
        Line2D([], [], ls="", marker="+", color="k", mew=1.3, label="slid while rising"),
        Line2D([], [], ls="", marker="x", color="0.6", label="infeasible start"),
        *(
            [Line2D([], [], ls="", marker="o", mfc="none", mec="0.75", label="not run (interrupted)")]
            if any(r.get("failure") == "interrupted" for r in rows)
            else []
        ),
    ]
    fig.legend(handles=handles, fontsize=8, loc="outside lower center", ncol=6)
    fig.suptitle(
        title or "Section X rule against the constant-torque lift runs (numbers: the lower disc's rise in radii)"
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)
