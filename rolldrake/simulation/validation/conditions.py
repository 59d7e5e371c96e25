"""The condition_1 and condition_3 topics: Table I's grasps in Drake against
the rigid model's verdicts (`rolldrake.analysis.rigid`). Condition 1: (b)
against (c) with the fingers locked (`condition_1_rows`); Condition 3: (a)
against (c) commanded to drop an object (`condition_3_rows`)."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis.rigid import kernel_acceleration, min_normal_force_needed, need_text
from rolldrake.simulation.scenario import Move, Scenario
from rolldrake.simulation.validation.forces import FORCE_ABS_TOL, FORCE_REL_TOL
from rolldrake.simulation.validation.rows import Row, measured_row, outcome_row, value_row
from rolldrake.simulation.validation.runs import locked_run, run

#: Condition 1: a disc "moves" when its fitted |y-ddot| is above 2 LOCK_TOL g (the outcome rows)
LOCK_TOL = 0.05
#: Condition 1's error budget of the fitted accelerations (docs/decisions/validation-tolerances.md):
#: how much of the start squeeze (runs.LOCK_SQUEEZE) the contacts may give back over the fit [m] (point: all of
#: it; hydroelastic: from the 4 mm start to the 1.5 mm that 18 N press in), fitted as 2 d / T^2
LOCK_GIVEN_BACK = {"point": 3e-4, "hydroelastic": 2.5e-3}
#: the rigid acceleration is taken at the start; along the fall (3.3 cm in 0.1 s, the discs roll 0.33 rad) the
#: grasp changes and so does the acceleration: a fraction of it (reference runs 0.8-1.5 % above)
LOCK_FIT = 0.03


def lock_budget(predicted: float, duration: float, model: str) -> dict:
    """The error budget [m/s^2] of a Condition 1 acceleration row."""
    return {
        "compliance: squeeze given back, 2 d / T^2": 2 * LOCK_GIVEN_BACK[model] / duration**2,
        "fitting window: rigid acceleration at the start": LOCK_FIT * abs(predicted),
    }


#: why a rolling grasp's compliant-contact acceleration is a measured row (no verdict): the rigid model has
#: no rolling resistance, and no model of the patches' resistance is compared with it here
#: (docs/decisions/validation-tolerances.md)
ROLLING_UNMODELLED = "compliant patches: rolling resistance not modelled, measured with no verdict"


def condition_1_rows(duration: float, models=("point",)) -> tuple[list[Row], dict]:
    """Table I (b) fails Condition 1: with the fingers held still both discs
    still descend, rolling on the pads and on each other, with the
    acceleration the rigid model gives along Ker [D_LB; D_O]; (c) passes:
    the same test leaves its discs in place."""
    rows, curves = [], {}
    g = 9.81
    for name, model in ((n, m) for m in models for n in ("fig3b", "fig3c")):
        r, accel = locked_run(name, duration, model)
        pred, K = kernel_acceleration(r.ts.grasp, r.sc.gravity)
        model = r.sc.plant.contact_model
        title = f"{name} (Condition 1 {'fails' if K.shape[1] else 'holds'}, dim Ker = {K.shape[1]}): fingers locked"
        moves = float(np.max(np.abs(accel[1::3])) > 2 * LOCK_TOL * g)
        rows.append(
            outcome_row(
                "condition_1",
                f"{title}, the discs move (1) or stay (0)",
                predicted=K.shape[1] > 0,
                measured=moves,
                contact_model=model,
                note=f"largest fitted |y-ddot| {np.max(np.abs(accel[1::3])):.3g} m/s^2 "
                f"(moving: above {2 * LOCK_TOL * g:.3g}); {r.failure or 'no failure'}",
            )
        )
        rolls = model != "point" and K.shape[1] > 0  # decided before looking at the run
        for i, o in enumerate(r.ts.grasp.objects):
            note = r.failure or f"fitted over {r.log['t'][-1]:.2f} s; rigid model along Ker [D_LB; D_O]"
            if rolls:
                row = measured_row(
                    "condition_1",
                    f"{title}, {o.name}.y-ddot",
                    pred[3 * i + 1],
                    accel[3 * i + 1],
                    unit="m/s^2",
                    contact_model=model,
                    note=f"{note}; {ROLLING_UNMODELLED}",
                )
            else:
                row = value_row(
                    "condition_1",
                    f"{title}, {o.name}.y-ddot",
                    pred[3 * i + 1],
                    accel[3 * i + 1],
                    budget=lock_budget(pred[3 * i + 1], duration, "point" if model == "point" else "hydroelastic"),
                    unit="m/s^2",
                    contact_model=model,
                    note=note,
                )
            rows.append(row)
        curves[name if model == "point" else f"{name} {model}"] = (r.log["t"], r.log["p_B"][:, :, 1])
    return rows, curves


#: the commanded moves: left.y falls over [C3_START, C3_START + C3_T] along a
#: minimum-jerk profile (peak acceleration 5.77 delta / T^2) peaking at these
#: fractions of g downwards: (a) can follow the first, not the others
C3_START, C3_T, C3_PEAKS = 0.1, 0.1, (0.3, 1.0, 1.5)
#: the threshold search: Drake's bisection stops when its bracket is at most
#: C3_RES wide [g] (or after C3_PROBES runs); the rigid model's by LP to 1e-4 g
C3_RES, C3_PROBES = 0.025, 6
#: the threshold's tolerance [g]: half the bisection's last bracket (<= C3_RES / 2)
#: plus C3_LAG for what the rigid LP leaves out: the realized peak acceleration
#: lags the commanded one (eq. 25 sampled at 4 ms, compliant contacts; measured
#: in the followed probes, docs/decisions/validation-tolerances.md)
C3_LAG = 0.05
#: the other disc's move, per grasp: its threshold is set by the other edge of a finger's cone (eq. 16), which
#: left.y's does not test (the mutation "cone_edge_0"); bisected from C3_OTHER_START (followed, not followed)
C3_OTHER, C3_OTHER_START = {"fig3a": "right.y"}, (0.3, 1.0)


def _c3_run(name: str, model: str, peak_g: float, duration: float, coord: str = "left.y"):
    """Grasp `name` commanded `coord` (left.y) down along the minimum-jerk move peaking
    at peak_g g; the run and the commanded accelerations of zeta over the move."""
    from rolldrake.simulation.runs.builders import minimum_jerk_moves

    delta = -peak_g * 9.81 * C3_T**2 / 5.7735
    sc = Scenario(
        grasp=f"package://rolldrake/grasps/{name}.yaml", moves=[Move(coord, delta, C3_START, C3_START + C3_T)]
    )
    # with fallback: a designed hand's pads that touch each other (rigid boxes) are point contacts, which the
    # run's checks then report as an unexpected contact, instead of Drake refusing the hydroelastic query
    sc.plant.contact_model = "hydroelastic_with_fallback" if model == "hydroelastic" else model
    sc.duration, sc.log_period = duration, 0.004
    sc.control_period = sc.internal_force.period = 0.004  # eq. 25 at 250 Hz, the squeeze at every control step
    r = run(sc, force=True)
    traj = minimum_jerk_moves(np.zeros(len(r.ts.zeta)), r.ts.zeta, sc.moves, sc.duration)
    acc = np.array([traj.EvalDerivative(t, 2)[:, 0] for t in np.linspace(C3_START, C3_START + C3_T, 101)])
    return r, delta, acc


def _need(grasp, zeta, peak_g: float, gravity, coord: str = "left.y") -> float:
    """The rigid model's best smallest normal force at the move's two peak
    accelerations (down at the start, up at the end: +-peak_g g on `coord`)."""
    a = np.zeros(len(zeta))
    out = np.inf
    for sign in (-1.0, 1.0):
        a[zeta.index(coord)] = sign * peak_g * 9.81
        out = min(out, min_normal_force_needed(grasp, a, gravity))
    return out


def lp_threshold(grasp, zeta, gravity, top: float = 3.0, coord: str = "left.y") -> float:
    """The smallest peak [g] of the move at which the rigid LP has no contact
    force inside the cones that pushes (bisection to 1e-4 g); inf when every
    peak up to `top` g has one (an internal force raises every normal force)."""
    if _need(grasp, zeta, top, gravity, coord) > 0:
        return np.inf
    lo, hi = 0.0, top
    while hi - lo > 1e-4:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _need(grasp, zeta, mid, gravity, coord) > 0 else (lo, mid)
    return (lo + hi) / 2


def drake_threshold(
    name: str, model: str, duration: float, followed: dict, coord: str = "left.y"
) -> tuple[float, float, dict]:
    """Bisect in Drake the peak [g] at which the move is first not followed
    (contact lost, slip, ...), from `followed` (peak -> followed, the rows'
    runs): between the highest followed peak and the lowest one not followed,
    up to C3_PROBES short runs, until the bracket is at most C3_RES wide.
    Returns (lo, hi, every probe's peak -> followed); hi inf when every peak
    was followed."""
    seen = dict(followed)
    for _ in range(C3_PROBES):
        lo = max((p for p, ok in seen.items() if ok), default=0.0)
        hi = min((p for p, ok in seen.items() if not ok and p > lo), default=np.inf)
        if not np.isfinite(hi) or hi - lo <= C3_RES:
            break
        mid = round((lo + hi) / 2, 6)
        r, _, _ = _c3_run(name, model, mid, duration, coord)
        seen[mid] = r.failure is None
    lo = max((p for p, ok in seen.items() if ok), default=0.0)
    hi = min((p for p, ok in seen.items() if not ok and p > lo), default=np.inf)
    return lo, hi, seen


def _text(x: float) -> str:
    return f"{x:.3g} g" if np.isfinite(x) else "none"


def condition_3_rows(duration: float, models=("point",)) -> tuple[list[Row], dict]:
    """Table I (a) fails Condition 3, (c) passes it: both (generated hands,
    gravity on, the squeeze QP at every control step) are commanded left.y
    down with a minimum-jerk peak of C3_PEAKS g. The rigid model predicts
    whether some contact force inside the cones produces the move's peak
    accelerations (the smallest normal force it can keep; -inf: a contact
    would have to pull); the run shows whether it ends without a failure
    (contact lost, slip, ...). Then the threshold: the LP's smallest peak with
    no pushing force (`lp_threshold`) against Drake's, bisected (`drake_threshold`)."""
    rows, curves = [], {}
    for name, model in ((n, m) for m in models for n in ("fig3a", "fig3c")):
        followed, last = {}, None
        for peak_g in C3_PEAKS:
            r, delta, acc = _c3_run(name, model, peak_g, duration)
            zeta, last = r.ts.zeta, r
            iy = zeta.index("left.y")
            need = min(
                min_normal_force_needed(r.ts.grasp, acc[k], r.sc.gravity)
                for k in (int(np.argmin(acc[:, iy])), int(np.argmax(acc[:, iy])))
            )
            window = (r.log["t"] >= C3_START) & (r.log["t"] <= C3_START + C3_T + 0.05)
            fmin = float(np.min(r.log["f_normal"][window])) if window.any() else 0.0
            kept = followed[peak_g] = r.failure is None
            verdict = "holds" if r.ts.report.condition_3 else "fails"
            rows.append(
                outcome_row(
                    "condition_3",
                    f"{name} (Condition 3 {verdict}): left.y down {-delta * 100:.2g} cm, peak {peak_g:g} g; "
                    "followed (1) or not (0)",
                    predicted=need > 0,
                    measured=kept,
                    contact_model=r.sc.plant.contact_model,
                    note=f"rigid model's best smallest normal force {need_text(need)} at the peak accelerations; "
                    f"simulated smallest normal force {fmin:.3g} N; {r.failure or 'no failure'}",
                )
            )
            if r.ts.report.I_I == 0 and need > 0 and kept:  # no internal force: the rigid model's forces are unique
                rows.append(force_row(name, need, fmin, r.sc.plant.contact_model))
            curves[f"{name}, {peak_g:g} g" + ("" if model == "point" else f", {model}")] = (
                r.log["t"],
                r.log["zeta"][:, iy],
                r.log["zeta_d"][:, iy],
            )
        lp = lp_threshold(last.ts.grasp, last.ts.zeta, last.sc.gravity)
        rows.append(threshold_row(name, model, lp, *drake_threshold(name, model, duration, followed)))
        if name in C3_OTHER:
            rows.append(other_threshold_row(name, model, duration))
    return rows, curves


def other_threshold_row(name: str, model: str, duration: float) -> Row:
    """The threshold row of the other disc's move (C3_OTHER), its bisection started from C3_OTHER_START."""
    coord = C3_OTHER[name]
    followed, last = {}, None
    for peak_g in C3_OTHER_START:
        last, _, _ = _c3_run(name, model, peak_g, duration, coord)
        followed[peak_g] = last.failure is None
    lp = lp_threshold(last.ts.grasp, last.ts.zeta, last.sc.gravity, coord=coord)
    return threshold_row(name, model, lp, *drake_threshold(name, model, duration, followed, coord), coord=coord)


def force_row(name: str, need: float, fmin: float, model: str) -> Row:
    """The rigid model's smallest normal force (unique when I_I = 0) against the run's."""
    return value_row(
        "condition_3",
        f"{name}: smallest normal force during that move (unique: I_I = 0)",
        need,
        fmin,
        budget={
            "compliant contacts and the 4 ms sampled eq. 25": FORCE_ABS_TOL,
            "the realized accelerations off the commanded ones (5 % of the force)": FORCE_REL_TOL * need,
        },
        unit="N",
        contact_model=model,
    )


def threshold_row(name: str, model: str, lp: float, lo: float, hi: float, seen: dict, coord: str = "left.y") -> Row:
    """The threshold peak: the rigid LP's (`lp`) against Drake's bisection
    (`drake_threshold`'s lo, hi, seen), within half the last bracket plus
    C3_LAG; a threshold on one side only fails."""
    drake = (lo + hi) / 2 if np.isfinite(hi) else np.inf
    budget = (("bisection: half the last bracket", (hi - lo) / 2),) if np.isfinite(hi) else ()
    budget += (("realized peak overshoots the commanded one (C3_LAG)", C3_LAG),)
    tol = sum(v for _, v in budget)
    probes = ", ".join(f"{p:.4g} g {'followed' if ok else 'not'}" for p, ok in sorted(seen.items()))
    if np.isfinite(lp) and np.isfinite(drake):
        err, passed = abs(drake - lp), abs(drake - lp) <= tol
    else:  # both unbounded (up to the highest peak run) passes, one of them fails
        err, passed = (0.0, True) if np.isfinite(lp) == np.isfinite(drake) else (np.inf, False)
    return Row(
        topic="condition_3",
        name=f"{name}: threshold peak of the downward move{'' if coord == 'left.y' else ' of ' + coord}, "
        f"LP {_text(lp)} vs Drake {_text(drake)}",
        predicted=float(lp) if np.isfinite(lp) else float(max(seen)),
        measured=float(drake) if np.isfinite(drake) else float(max(seen)),
        tolerance=float(tol),
        passed=bool(passed),
        error=float(err) if np.isfinite(err) else None,
        unit="g",
        contact_model=model,
        budget=budget,
        note=f"Drake bracket [{lo:.4g}, {_text(hi)}] from the probes {probes}; LP to 1e-4 g "
        f"(a value 'none': no threshold, shown as the highest peak run)",
    )
