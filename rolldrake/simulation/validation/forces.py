"""The contact_force topic: eq. 11, the force between the objects from the
finger contact forces, gravity and D_O-dot p_B-dot, against the force Drake
reports between them, at every sample of the Fig. 6 run."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis.constraints import object_inertia
from rolldrake.simulation.systems.recorder import unpack
from rolldrake.simulation.validation.rows import Row, series_row
from rolldrake.simulation.validation.runs import Run

#: tolerance of the Condition 3 force rows (conditions.force_row): an absolute part plus a fraction of the force
FORCE_REL_TOL, FORCE_ABS_TOL = 0.05, 0.3

#: eq. 11's error budget [N] per contact model, the same for the normal and the tangential component
#: (docs/decisions/validation-tolerances.md)
FORCE_BUDGET = {
    "point": {
        # eq. 11 assumes D_O p_B-ddot + D_O-dot p_B-dot = 0; the compliant contact's depth accelerates:
        # effective mass 0.5 kg (two 1 kg discs) x depth acceleration <= 0.05 m/s^2 (its rate, <= 1.6 mm/s in the
        # reference run, changes within ~30 ms)
        "compliance: depth acceleration": 0.025,
        # the forces of a 1 ms step act on the geometry of its start, the state is its end: force <= 30 N x turn of
        # the line of centres <= 0.1 rad/s (relative speed <= 0.02 m/s over 2 r = 0.2 m) x 1 ms
        "time step": 0.003,
        # D_O-dot by central differences with eps = 1e-6 along q-dot: O(eps^2)
        "finite differences": 1e-6,
    },
    "hydroelastic": {
        # the compliant discs press into each other at up to 28 mm/s within ~15 ms: 0.5 kg x 2 m/s^2
        "compliance: depth acceleration": 1.0,
        "time step": 0.003,
        "finite differences": 1e-6,
    },
}


def eq11_force(D_O, Minv, w_F, h_B, DOdot, pdot_B) -> np.ndarray:
    """Eq. 11: f_CO = (D_O M_B^-1 D_O^T)^-1 (-D_O M_B^-1 w_F + D_O M_B^-1 h_B - D_O-dot p_B-dot),
    w_F the fingers' wrench on the objects, h_B gravity's."""
    S = D_O @ Minv @ D_O.T
    return np.linalg.solve(S, -D_O @ Minv @ w_F + D_O @ Minv @ h_B - DOdot @ pdot_B)


def contact_force_rows(r: Run, t_from: float) -> tuple[list[Row], dict]:
    """Eq. 11 at every sample: the force between objects from Drake's finger
    contact forces (their wrenches on the objects, moments included), gravity
    (in h_B) and D_O-dot p_B-dot (central differences of D_O along the
    motion), against the force Drake reports between the objects; normal
    (along the line of centres) and tangential components."""
    ts, log, model = r.ts, r.log, r.sc.plant.contact_model
    grasp = ts.grasp
    rec = unpack(log["recorder"].T)
    t = log["t"]
    idx = np.flatnonzero((t >= t_from) & rec["present"].all(axis=1))
    M_B = object_inertia(grasp)
    Minv = np.linalg.inv(M_B)
    g_vec = np.asarray(r.sc.gravity, float)[:2]
    h_B = np.concatenate([[-o.mass * g_vec[0], -o.mass * g_vec[1], 0.0] for o in grasp.objects])
    nq = ts.plant.num_positions()
    pred, meas, normals = [], [], []
    for k in idx:
        x = r.states[k]
        geo = ts.estimator.geometry(x)
        w_F = np.zeros(3 * grasp.m)
        for j, fc in enumerate(grasp.finger_contacts):
            i = fc.object
            c, f, mom = rec["point"][k, j, :2], rec["force"][k, j, :2], rec["moment"][k, j, 2]
            d = c - geo.p_B[3 * i : 3 * i + 2]
            w_F[3 * i : 3 * i + 3] += [f[0], f[1], d[0] * f[1] - d[1] * f[0] + mom]
        eps = 1e-6
        qdot = x[nq:]
        xp, xm = x.copy(), x.copy()
        xp[:nq] += eps * qdot
        xm[:nq] -= eps * qdot
        DOdot = (ts.estimator.geometry(xp).D_O - ts.estimator.geometry(xm).D_O) / (2 * eps)
        pred.append(eq11_force(geo.D_O, Minv, w_F, h_B, DOdot, geo.pdot_B))
        meas.append(rec["force"][k, grasp.n :, :2].ravel())
        normals.append(geo.n_O)
    pred, meas, normals = np.array(pred), np.array(meas), np.array(normals)
    rows, curves = [], {}
    for c, oc in enumerate(grasp.object_contacts):
        n = normals[:, c]
        tng = np.c_[-n[:, 1], n[:, 0]]
        P, Mv = pred[:, 2 * c : 2 * c + 2], meas[:, 2 * c : 2 * c + 2]
        fn_p, fn_m = (P * n).sum(1), (Mv * n).sum(1)
        ft_p, ft_m = (P * tng).sum(1), (Mv * tng).sum(1)
        budget = FORCE_BUDGET["point" if model == "point" else "hydroelastic"]
        name = f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}"
        for part, p_, m_ in (("normal", fn_p, fn_m), ("tangential", ft_p, ft_m)):
            rows.append(
                series_row(
                    "contact_force",
                    f"eq. 11 force between {name}: {part}",
                    p_,
                    m_,
                    budget=budget,
                    unit="N",
                    contact_model=model,
                )
            )
        curves[name] = (t[idx], fn_p, fn_m, ft_p, ft_m)
    return rows, curves
