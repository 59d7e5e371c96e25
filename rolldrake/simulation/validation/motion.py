"""The motion topic: eq. 6 (p_B-dot = B zeta-dot, p_LF-dot = L zeta-dot) at
every sample of the Fig. 6 run, within an error budget per row fixed before
the run (`MOTION_BUDGET`: the constraint violations a compliant, discretely
stepped contact may have, propagated through the grasp's geometry,
`motion_budgets`); the measured depth rates (`depths`) are shown in the note."""

from __future__ import annotations

import numpy as np

from rolldrake.simulation.validation.kinematics import finger_point_velocity, pad_depth
from rolldrake.simulation.validation.rows import Row, series_row
from rolldrake.simulation.validation.runs import Run

#: eq. 6's error budget [m/s] per contact model: how fast a contact of the Fig. 6
#: run may violate the rigid rolling constraint (docs/decisions/validation-tolerances.md).
#: "normal" terms act along a contact normal, "tangential" along the contact tangent.
MOTION_BUDGET = {
    "point": {
        # normal: the depth of a compliant contact changes as the squeeze and eq. 25 change its force;
        # reference Fig. 6 run of 2026-12-21 (0.02-1 s): pads up to 9.5 mm/s, discs 1.6 mm/s
        "pad depth rate": 12e-3,
        "object-contact depth rate": 2.5e-3,
        # tangential: SAP's regularized friction (sap_near_rigid_threshold 0.1) lets a rolling contact creep
        "slip": 0.3e-3,
        # tangential: a compliant contact rolls on r - d, not r: d x |phi-dot| <= 1 rad/s (the 0.04 rad initial
        # error of left.phi closed at K_P = 1000); d <= 2.5 mm on a pad, 0.5 mm between the discs (reference: 2.4, 0.4)
        "pad rolling radius": 2.5e-3,
        "object-contact rolling radius": 0.5e-3,
        # both: SAP meets the constraint at the end of the 1 ms step on the geometry of its start:
        # speed <= 0.1 m/s x turn rate <= 1 rad/s x 1 ms
        "time step": 0.1e-3,
    },
    "hydroelastic": {
        # reference run: pads up to 8.6 mm/s, the compliant discs pressing into each other 28 mm/s (first 30 ms)
        "pad depth rate": 12e-3,
        "object-contact depth rate": 35e-3,
        "slip": 0.3e-3,
        "pad rolling radius": 2.5e-3,  # d <= 2.5 mm (reference 2.4) x 1 rad/s
        "object-contact rolling radius": 4e-3,  # d <= 4 mm (reference 3.6) x 1 rad/s
        "time step": 0.1e-3,
    },
}
#: the terms along a contact's normal and along its tangent
NORMAL, TANGENTIAL = ("depth rate", "time step"), ("slip", "rolling radius", "time step")


def depths(r: Run) -> np.ndarray:
    """Depth of every contact (samples x (n + r)) from the geometry: a disc
    in its pad (radius minus centre-to-pad distance), two discs (sum of the
    radii minus the distance of the centres)."""
    ts, grasp = r.ts, r.ts.grasp
    out = []
    for x in r.states:
        g = ts.estimator.geometry(x)
        row = [
            pad_depth(g, j, fc.object, grasp.objects[fc.object].radius) for j, fc in enumerate(grasp.finger_contacts)
        ]
        for oc in grasp.object_contacts:
            d = g.p_B[3 * oc.i : 3 * oc.i + 2] - g.p_B[3 * oc.l : 3 * oc.l + 2]
            row.append(grasp.objects[oc.i].radius + grasp.objects[oc.l].radius - np.linalg.norm(d))
        out.append(row)
    return np.array(out)


def _coupling(g, E: np.ndarray) -> np.ndarray:
    """How a violation of the object contacts' rolling moves eq. 6's p_B-dot:
    with [D_O; E_B] B = [0; I], p_B-dot - B zeta-dot = C (D_O p_B-dot), C the
    first columns of [D_O; E_B]^-1; returned |C| per (normal, tangential)
    component of each object contact (k m x 2 r)."""
    D_O = g.D_O
    C = np.linalg.inv(np.vstack([D_O, E]))[:, : D_O.shape[0]]
    R = np.zeros((D_O.shape[0], D_O.shape[0]))
    for k, n in enumerate(np.atleast_2d(g.n_O)):
        R[2 * k : 2 * k + 2, 2 * k] = n
        R[2 * k : 2 * k + 2, 2 * k + 1] = [-n[1], n[0]]
    return np.abs(C @ R)


def _terms(budget: dict, side: tuple, contact: str) -> dict:
    return {f"{contact} {k}": v for k, v in budget.items() if any(k.endswith(s) for s in side)}


def motion_budgets(g, zeta, grasp, model: str) -> tuple[dict, dict]:
    """The error budget [m/s] of each eq. 6 row, from MOTION_BUDGET and the
    grasp's geometry `g` (the first compared sample): {coordinate name: budget}
    for the object coordinates not in zeta (angular rows as rim speeds), {finger
    index: budget} for the fingers' contact points (a pad's own terms plus the
    budgets of its object's coordinates that are not in zeta)."""
    b = MOTION_BUDGET["point" if model == "point" else "hydroelastic"]
    names = [f"{o.name}.{c}" for o in grasp.objects for c in ("x", "y", "phi")]
    E = np.eye(len(names))[[names.index(z) for z in zeta]]
    Cnt = _coupling(g, E) if grasp.r else np.zeros((len(names), 0))
    normal = {k.replace("object-contact ", ""): v for k, v in b.items() if not k.startswith("pad")}
    pads = {k.replace("pad ", ""): v for k, v in b.items() if not k.startswith("object")}
    free = {}
    for c, nme in enumerate(names):
        if nme in zeta:
            continue
        scale = grasp.objects[c // 3].radius if c % 3 == 2 else 1.0
        terms: dict[str, float] = {}
        for k in range(grasp.r):
            for side, col in ((NORMAL, 2 * k), (TANGENTIAL, 2 * k + 1)):
                for term, v in _terms(normal, side, "object contact").items():
                    terms[term] = terms.get(term, 0.0) + scale * Cnt[c, col] * v
        free[nme] = {k: v for k, v in terms.items() if v > 1e-9}  # no term the geometry does not couple
    pad = {"pad depth rate": b["pad depth rate"], **_terms(pads, TANGENTIAL, "pad")}
    fingers = {}
    for j, fc in enumerate(grasp.finger_contacts):
        terms = dict(pad)
        own = [nme for nme in free if names.index(nme) // 3 == fc.object]
        if own:  # the object's velocity errors move the contact point by as much (rim speed for phi)
            terms[f"{', '.join(own)} rows' budgets"] = sum(sum(free[nme].values()) for nme in own)
        fingers[j] = terms
    return free, fingers


def motion_rows(r: Run, t_from: float) -> list[Row]:
    """Eq. 6 at every sample: p_B-dot = B zeta-dot for the object velocity
    components that are not in zeta (predicted from zeta-dot by the current
    geometry's B), and p_LF-dot = L zeta-dot (L = D_LB B) against each finger's
    contact-point velocity from the simulated joint rates; each row within its
    budget (`motion_budgets`), the largest error over the run."""
    ts, log, model = r.ts, r.log, r.sc.plant.contact_model
    t = log["t"]
    idx = np.flatnonzero(t >= t_from)
    rates = np.abs(np.gradient(depths(r), t, axis=0))[idx]
    names = [f"{o.name}.{c}" for o in ts.grasp.objects for c in ("x", "y", "phi")]
    free = [k for k, nme in enumerate(names) if nme not in ts.zeta]
    radius = np.repeat([o.radius for o in ts.grasp.objects], 3)
    scale = np.where(np.arange(3 * ts.grasp.m) % 3 == 2, radius, 1.0)  # angular rates as rim speeds
    pB_pred, pB_meas, LF_pred, LF_meas = [], [], [], []
    for k in idx:
        g = ts.estimator.geometry(r.states[k])
        pB_pred.append(g.B @ g.zeta_dot * scale)
        pB_meas.append(g.pdot_B * scale)
        LF_pred.append(g.D_LB @ g.B @ g.zeta_dot)
        LF_meas.append(
            np.concatenate([finger_point_velocity(g, ts.hand, j, g.contact_W[j])[0] for j in range(ts.grasp.n)])
        )
    pB_pred, pB_meas, LF_pred, LF_meas = map(np.array, (pB_pred, pB_meas, LF_pred, LF_meas))
    b_free, b_fingers = motion_budgets(ts.estimator.geometry(r.states[idx[0]]), ts.zeta, ts.grasp, model)
    n = ts.grasp.n
    note = (
        "budget per row (MOTION_BUDGET, fixed before the run); measured depth rates, largest: pads "
        f"{rates[:, :n].max() * 1e3:.1f} mm/s"
        + (f", object contacts {rates[:, n:].max() * 1e3:.1f} mm/s" if ts.grasp.r else "")
    )
    rows = []
    for c in free:
        rows.append(
            series_row(
                "motion",
                f"eq. 6 p_B-dot = B zeta-dot: {names[c]}-dot (not in zeta)",
                pB_pred[:, c],
                pB_meas[:, c],
                budget=b_free[names[c]],
                unit="m/s" if c % 3 != 2 else "m/s (rad/s x r)",
                contact_model=model,
                note=note,
            )
        )
    for j in range(n):
        sp_pred, sp_meas = LF_pred[:, 2 * j : 2 * j + 2], LF_meas[:, 2 * j : 2 * j + 2]
        err = np.linalg.norm(sp_pred - sp_meas, axis=1)
        kmax = int(np.argmax(np.linalg.norm(sp_meas, axis=1)))
        budget = tuple((k, float(v)) for k, v in b_fingers[j].items())
        tol = float(sum(v for _, v in budget))
        rows.append(
            Row(
                topic="motion",
                name=f"eq. 6 p_LF-dot = L zeta-dot: finger {ts.hand.fingers[j].name} contact-point speed",
                predicted=float(np.linalg.norm(sp_pred[kmax])),
                measured=float(np.linalg.norm(sp_meas[kmax])),
                tolerance=tol,
                passed=bool(err.max() <= tol),
                error=float(err.max()),
                unit="m/s",
                contact_model=model,
                note=note,
                budget=budget,
            )
        )
    return rows
