"""The motion topic: eq. 6 (p_B-dot = B zeta-dot, p_LF-dot = L zeta-dot) at
every sample of the Fig. 6 run, each sample's tolerance widened by the rate
at which the compliant contacts' depths change (`depths`)."""

from __future__ import annotations

import numpy as np

from rolldrake.simulation.validation.kinematics import finger_point_velocity, pad_depth
from rolldrake.simulation.validation.rows import Row, bounded_row
from rolldrake.simulation.validation.runs import Run

#: tolerance of eq. 6 beyond the compliance [m/s]: the pure-rolling
#: constraint holds up to slip (measured below 0.3 mm/s); the rigid model's
#: other neglect, the rate at which each compliant contact's depth changes,
#: is measured and added sample by sample (docs/decisions/validation-tolerances.md)
MOTION_TOL = 2e-3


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


def motion_rows(r: Run, t_from: float) -> list[Row]:
    """Eq. 6 at every sample: p_B-dot = B zeta-dot for the object velocity
    components that are not in zeta (predicted from zeta-dot by the current
    geometry's B), and p_LF-dot = L zeta-dot (L = D_LB B) against each finger's
    contact-point velocity from the simulated joint rates. Each sample's
    tolerance is MOTION_TOL plus the sum of the contacts' depth rates then
    (each error is a combination of these constraint violations; shown: the
    tolerance at the sample nearest to failing, with its error)."""
    ts, log, model = r.ts, r.log, r.sc.plant.contact_model
    t = log["t"]
    idx = np.flatnonzero(t >= t_from)
    rates = np.abs(np.gradient(depths(r), t, axis=0))[idx]
    depth_rate, tol = rates.max(axis=1), MOTION_TOL + rates.sum(axis=1)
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
    note = (
        f"tolerance {MOTION_TOL * 1e3:g} mm/s + the sum of the contacts' depth rates "
        f"(measured; the fastest {depth_rate.max() * 1e3:.1f} mm/s)"
    )
    rows = []
    for c in free:
        rows.append(
            bounded_row(
                "motion",
                f"eq. 6 p_B-dot = B zeta-dot: {names[c]}-dot (not in zeta)",
                pB_pred[:, c],
                pB_meas[:, c],
                tolerance=tol,
                unit="m/s" if c % 3 != 2 else "m/s (rad/s x r)",
                contact_model=model,
                note=note,
            )
        )
    for j in range(ts.grasp.n):
        sp_pred, sp_meas = LF_pred[:, 2 * j : 2 * j + 2], LF_meas[:, 2 * j : 2 * j + 2]
        err = np.linalg.norm(sp_pred - sp_meas, axis=1)
        kmax, worst = int(np.argmax(np.linalg.norm(sp_meas, axis=1))), int(np.argmax(err / tol))
        rows.append(
            Row(
                topic="motion",
                name=f"eq. 6 p_LF-dot = L zeta-dot: finger {ts.hand.fingers[j].name} contact-point speed",
                predicted=float(np.linalg.norm(sp_pred[kmax])),
                measured=float(np.linalg.norm(sp_meas[kmax])),
                tolerance=float(tol[worst]),
                passed=bool(np.all(err <= tol)),
                error=float(err[worst]),
                unit="m/s",
                contact_model=model,
                note=note,
            )
        )
    return rows
