"""The mutation check of the validation: can its rows fail? Each mutation
breaks the implementation on purpose (a sign in eq. 6's B, a wrong radius in
D_O, B's columns transposed, a term of eq. 11 missing, a wrong friction-cone
edge); the fast rows (`fast_rows`: eq. 6 and eq. 11 over a short Fig. 6 run,
the Fig. 3(a) Condition 3 force row and its two threshold rows, left.y's and
right.y's) are recomputed from the
same stored runs (`fast_runs`) with the mutation in place, and the rows that
pass unmutated but fail mutated are the ones that caught it
(`mutation_table`; scripts/mutation_table.py writes docs/data/mutations.json,
tests/test_validation_mutations.py checks it)."""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

#: the Fig. 6 run's length [s] (point contact) and the Fig. 3(a) probes' (as `--quick`)
FIG6_DURATION, C3_DURATION = 0.3, 0.25
SETTLE = 0.02  # the suite's t_from


def fast_runs() -> dict:
    """The stored runs: the Fig. 6 point-contact run, Fig. 3(a) at 0.3 g
    (its smallest normal force during the move) and the Drake bisection of
    its threshold (from 0.3 g followed and 1 g not: the suite's rows)."""
    from rolldrake.simulation.validation import conditions as c3
    from rolldrake.simulation.validation.runs import run, validation_scenario

    fig6 = run(validation_scenario("point", FIG6_DURATION))
    r, _, acc = c3._c3_run("fig3a", "point", 0.3, C3_DURATION)
    t = r.log["t"]
    window = (t >= c3.C3_START) & (t <= c3.C3_START + c3.C3_T + 0.05)
    r1, _, _ = c3._c3_run("fig3a", "point", 1.0, C3_DURATION)
    bracket = c3.drake_threshold("fig3a", "point", C3_DURATION, {0.3: r.failure is None, 1.0: r1.failure is None})
    # the other disc's move (right.y down), whose threshold the other edge of a finger's cone sets
    coord = c3.C3_OTHER["fig3a"]
    start = {p: c3._c3_run("fig3a", "point", p, C3_DURATION, coord)[0].failure is None for p in c3.C3_OTHER_START}
    other = c3.drake_threshold("fig3a", "point", C3_DURATION, start, coord)
    return {
        "fig6": fig6,
        "fig3a": r,
        "acc": acc,
        "fmin": float(np.min(r.log["f_normal"][window])),
        "bracket": bracket,
        "other": other,
    }


def fast_rows(runs: dict) -> list:
    """The rows recomputed from the stored runs with whatever is patched now."""
    from rolldrake.analysis.rigid import min_normal_force_needed
    from rolldrake.simulation.validation import conditions as c3
    from rolldrake.simulation.validation.forces import contact_force_rows
    from rolldrake.simulation.validation.motion import motion_rows

    fig6, r, acc = runs["fig6"], runs["fig3a"], runs["acc"]
    rows = motion_rows(fig6, SETTLE) + contact_force_rows(fig6, SETTLE)[0]
    iy = r.ts.zeta.index("left.y")
    need = min(
        min_normal_force_needed(r.ts.grasp, acc[k], r.sc.gravity)
        for k in (int(np.argmin(acc[:, iy])), int(np.argmax(acc[:, iy])))
    )
    rows.append(c3.force_row("fig3a", need, runs["fmin"], "point"))
    lp = c3.lp_threshold(r.ts.grasp, r.ts.zeta, r.sc.gravity)
    rows.append(c3.threshold_row("fig3a", "point", lp, *runs["bracket"]))
    coord = c3.C3_OTHER["fig3a"]
    lp_other = c3.lp_threshold(r.ts.grasp, r.ts.zeta, r.sc.gravity, coord=coord)
    rows.append(c3.threshold_row("fig3a", "point", lp_other, *runs["other"], coord=coord))
    return rows


@contextmanager
def _patched(obj, name, value):
    old = getattr(obj, name)
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


@contextmanager
def _geometry(runs, change):
    """The Fig. 6 run's estimator geometry passed through change(geometry, ts)."""
    ts = runs["fig6"].ts
    est = ts.estimator
    plain = type(est).geometry
    with _patched(est, "geometry", lambda x: change(plain(est, x), ts)):
        yield


def _E_B(ts) -> np.ndarray:
    names = [f"{o.name}.{c}" for o in ts.grasp.objects for c in ("x", "y", "phi")]
    return np.eye(len(names))[[names.index(z) for z in ts.zeta]]


def _b_sign(g, ts):
    """Eq. 6: the rows of B for the object coordinates not in zeta with the wrong sign."""
    keep = np.abs(_E_B(ts)).sum(axis=0) > 0
    B = g.B.copy()
    B[~keep] *= -1.0
    return g._replace(B=B)


def _b_transposed(g, ts):
    """B's first two columns swapped (zeta-dot's x_B1 and y_B1 taken for each other)."""
    return g._replace(B=g.B[:, [1, 0, *range(2, g.B.shape[1])]])


def _d_o_radius(g, ts, which: str, factor: float):
    """D_O built with one object's radius `factor` times too large (its phi
    column, which is linear in the radius), and B solved from it ([D_O; E_B] B = [0; I], eq. 6)."""
    D_O = g.D_O.copy()
    i = getattr(ts.grasp.object_contacts[0], which)
    D_O[:, 3 * i + 2] *= factor
    E = _E_B(ts)
    B = np.linalg.solve(np.vstack([D_O, E]), np.vstack([np.zeros((D_O.shape[0], E.shape[0])), np.eye(E.shape[0])]))
    return g._replace(D_O=D_O, B=B)


def _eq11_without(term: str):
    def f(D_O, Minv, w_F, h_B, DOdot, pdot_B):
        S = D_O @ Minv @ D_O.T
        parts = {"w_F": -D_O @ Minv @ w_F, "h_B": D_O @ Minv @ h_B, "D_O-dot": -DOdot @ pdot_B}
        return np.linalg.solve(S, sum(v for k, v in parts.items() if k != term))

    return f


def _wrong_edge(edge: int):
    """Every finger contact's edge `edge` (planar: 0 n - mu t, 1 n + mu t, with t = n rotated +90 deg)
    at 2 mu: the cone widened on that side."""

    def cones_of(grasp):
        from rolldrake.analysis import cones

        out = cones.contact_cones(grasp)
        for j, fc in enumerate(grasp.finger_contacts):
            wide = cones.cone_edges(cones.finger_normal(grasp, j), 2 * fc.friction, grasp.cone_edges)
            out[j] = out[j].copy()
            out[j][:, edge] = wide[:, edge]
        return out

    return cones_of


def mutations(runs: dict) -> dict:
    """name -> (what it breaks, a context manager putting it in place)."""
    from rolldrake.analysis import rigid
    from rolldrake.simulation.validation import forces

    return {
        "eq6_sign": ("eq. 6: B's rows of the coordinates not in zeta negated", lambda: _geometry(runs, _b_sign)),
        "B_transposed": ("eq. 6: B's columns for x_B1 and y_B1 swapped", lambda: _geometry(runs, _b_transposed)),
        "D_O_radius_i": (
            "eq. 3: D_O with the first object's radius (of the object contact) 10 % too large",
            lambda: _geometry(runs, lambda g, ts: _d_o_radius(g, ts, "i", 1.1)),
        ),
        "D_O_radius_l": (
            "eq. 3: D_O with the second object's radius (of the object contact) 10 % too large",
            lambda: _geometry(runs, lambda g, ts: _d_o_radius(g, ts, "l", 1.1)),
        ),
        "D_O_radius_l_50": (
            "eq. 3: D_O with the second object's radius 50 % too large",
            lambda: _geometry(runs, lambda g, ts: _d_o_radius(g, ts, "l", 1.5)),
        ),
        "eq11_no_fingers": (
            "eq. 11 without w_F (the fingers' wrench)",
            lambda: _patched(forces, "eq11_force", _eq11_without("w_F")),
        ),
        "eq11_no_gravity": (
            "eq. 11 without h_B (gravity)",
            lambda: _patched(forces, "eq11_force", _eq11_without("h_B")),
        ),
        "eq11_no_DOdot": (
            "eq. 11 without D_O-dot p_B-dot",
            lambda: _patched(forces, "eq11_force", _eq11_without("D_O-dot")),
        ),
        "cone_edge_0": (
            "eq. 16: each finger cone's edge n - mu t at 2 mu",
            lambda: _patched(rigid, "contact_cones", _wrong_edge(0)),
        ),
        "cone_edge_1": (
            "eq. 16: each finger cone's edge n + mu t at 2 mu",
            lambda: _patched(rigid, "contact_cones", _wrong_edge(1)),
        ),
    }


def _key(w) -> str:
    """A row's name without the numbers it shows (the threshold row's "LP x vs Drake y")."""
    return w.name.split(", LP")[0]


def _ratio(w) -> float:
    """error / tolerance of a row (inf: an error that cannot be a number, a threshold on one side only)."""
    if w.error is None:
        return 0.0 if w.passed else float("inf")
    return float(w.error / w.tolerance) if w.tolerance > 0 else float(not w.passed)


def mutation_table(runs: dict) -> dict:
    """The fast rows' verdicts unmutated, and per mutation the rows that then
    fail (passing unmutated): {"rows": n, "baseline_failed": [...], "mutations": {name: {...}}}."""
    base = fast_rows(runs)
    table = {}
    for name, (what, patch) in mutations(runs).items():
        with patch():
            mutated = fast_rows(runs)
        caught = [_key(b) for b, w in zip(base, mutated) if b.passed and not w.passed]
        # how near the rows came to catching it: the largest rise of a row's error / tolerance
        rise = max(_ratio(w) - _ratio(b) for b, w in zip(base, mutated))
        table[name] = {"what": what, "caught_by": caught, "largest_rise_of_error_over_tolerance": round(rise, 3)}
    return {
        "rows": len(base),
        "row_names": [_key(w) for w in base],
        "baseline_failed": [_key(w) for w in base if not w.passed],
        "mutations": table,
    }
