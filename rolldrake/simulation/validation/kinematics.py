"""The contact_kinematics topic: Montana's planar contact equations (eqs.
31-34) integrated from the simulated relative motion against the contact
points, for the Fig. 6 run's contacts (`contact_kinematics_rows`), the
hydroelastic patches' centroids (`centroid_offset_rows`) and an ellipse
rocking on the ground (`ellipse_rows`). Also the velocity helpers the motion
topic shares (`finger_point_velocity`)."""

from __future__ import annotations

import numpy as np

from rolldrake.analysis import montana as mt
from rolldrake.simulation.systems.recorder import unpack
from rolldrake.simulation.validation.rows import Row, series_row
from rolldrake.simulation.validation.runs import ELLIPSE, Run, ellipse_run

#: absolute part of the contact-kinematics tolerance [m]: Drake's contact point
#: moves with the penetration (point contact: up to 0.3 mm deep, the point is
#: the middle of it; hydroelastic: the patch centroid) - docs/decisions/validation-tolerances.md
KINEMATICS_ABS_TOL = 2e-5
#: relative part: the rolling radius of a compliant contact differs from the
#: geometric one by about the penetration over the radius (0.3 mm / 0.1 m)
KINEMATICS_REL_TOL = 0.02


def _kinematics_tolerance(measured, abs_tol: float = KINEMATICS_ABS_TOL) -> float:
    return abs_tol + KINEMATICS_REL_TOL * float(np.max(np.abs(measured)))


def _arc_row(name: str, predicted, measured, contact_model: str, unit: str = "m", abs_tol=KINEMATICS_ABS_TOL) -> Row:
    """A contact_kinematics row of a coordinate's travel, its tolerance from the measured travel."""
    return series_row(
        "contact_kinematics",
        name,
        predicted,
        measured,
        tolerance=_kinematics_tolerance(measured, abs_tol),
        unit=unit,
        contact_model=contact_model,
    )


def finger_point_velocity(g, hand, j, P):
    """Velocity of finger j's distal link at world point P and its angular rate."""
    a, b = hand.start[j], hand.start[j + 1]
    w = g.theta_dot[a:b]
    d = P - g.o[a:b]
    return np.array([-(w * d[:, 1]).sum(), (w * d[:, 0]).sum()]), float(w.sum())


def pad_depth(g, j, i, radius) -> float:
    """How deep disc i (of `radius`) is in finger j's pad: its radius minus the centre's distance from the pad."""
    normal = np.array([-g.pad_dir[j][1], g.pad_dir[j][0]])
    return radius - (g.p_B[3 * i : 3 * i + 2] - g.pad_origin[j]) @ normal


def _disc_point_velocity(g, i, P):
    p, v = g.p_B[3 * i : 3 * i + 3], g.pdot_B[3 * i : 3 * i + 3]
    d = P - p[:2]
    return v[:2] + v[2] * np.array([-d[1], d[0]]), float(v[2])


def _angle(v):
    return float(np.arctan2(v[1], v[0]))


def _relative_motion(P, centre, a, b) -> tuple[float, float]:
    """Montana's relative motion of body a on body b at the contact point P
    of a disc (centre `centre`): the sliding velocity along the disc's
    tangent there and the relative angular rate; a and b are (velocity at P,
    angular rate)."""
    ang = _angle(P - centre)
    tB = np.array([-np.sin(ang), np.cos(ang)])
    return (a[0] - b[0]) @ tB, a[1] - b[1]


def _first_stretch(idx: np.ndarray) -> np.ndarray:
    """The first unbroken run of consecutive sample indices."""
    return idx[: np.argmax(np.diff(np.r_[idx, -9]) != 1) + 1]


def _where(contact_model: str, drake: bool) -> str:
    """The row's contact_model text: the model and whose contact point is compared."""
    where = "Drake's contact point" if drake else "geometric contact point"
    return f"{contact_model}, {where}"


def contact_kinematics_rows(r: Run, t_from: float, source: str = "drake") -> tuple[list[Row], dict]:
    """Each finger contact (disc on a pad: circle on a line) and each object
    contact (disc on disc): the contact coordinates integrated from Montana's
    planar eqs. 31-32, driven by the simulated relative motion, against the
    coordinates of the contact point: Drake's (source "drake": the point
    contact's point, a patch's centroid) or the geometry's ("geometry": the
    foot of the perpendicular from the disc centre to the pad, the point on
    the line of centres). Errors as arc lengths [m]."""
    ts, log = r.ts, r.log
    rec = unpack(log["recorder"].T)
    if source == "geometry":
        rec["point"] = rec["point"].copy()
        for k, x in enumerate(r.states):
            g = ts.estimator.geometry(x)
            rec["point"][k, : ts.grasp.n, :2] = g.contact_W
            for c, oc in enumerate(ts.grasp.object_contacts):
                rec["point"][k, ts.grasp.n + c, :2] = (
                    g.p_B[3 * oc.i : 3 * oc.i + 2] - ts.grasp.objects[oc.i].radius * g.n_O[c]
                )
    model = _where(r.sc.plant.contact_model, source == "drake")
    t = log["t"]
    idx = _first_stretch(np.flatnonzero((t >= t_from) & rec["present"].all(axis=1)))
    grasp, hand = ts.grasp, ts.hand
    geoms = [ts.estimator.geometry(x) for x in r.states[idx]]
    rows, curves = [], {}
    pad = mt.Line((-1.0, 0.0))  # u_F = -s: along the distal x axis, outward normal +y
    for j, fc in enumerate(grasp.finger_contacts):
        i, rad = fc.object, grasp.objects[fc.object].radius
        uB_m, uF_m, vx, w = [], [], [], []
        for g, c in zip(geoms, rec["point"][idx, j, :2]):
            centre, phi = g.p_B[3 * i : 3 * i + 2], g.p_B[3 * i + 2]
            uB_m.append(_angle(c - centre) - phi)
            uF_m.append(-(c - g.pad_origin[j]) @ g.pad_dir[j])
            P = g.contact_W[j]
            rel = _relative_motion(P, centre, _disc_point_velocity(g, i, P), finger_point_velocity(g, hand, j, P))
            vx.append(rel[0])
            w.append(rel[1])
        uB_m, uF_m = np.unwrap(uB_m), np.array(uF_m)
        uB_p, uF_p = mt.integrate_planar_contact(mt.Circle(rad), pad, uB_m[0], uF_m[0], t[idx], vx, w)
        name = f"{hand.fingers[j].name}-{grasp.objects[i].name}"
        travel = f"{name}: travel along the pad (disc on a line)"
        rows.append(_arc_row(travel, uF_p - uF_p[0], uF_m - uF_m[0], model))
        rows.append(_arc_row(f"{name}: arc on the disc", rad * (uB_p - uB_p[0]), rad * (uB_m - uB_m[0]), model))
        curves[name] = (t[idx], uF_p - uF_p[0], uF_m - uF_m[0])
    n = grasp.n
    for k, oc in enumerate(grasp.object_contacts):
        ri, rl = grasp.objects[oc.i].radius, grasp.objects[oc.l].radius
        ui_m, ul_m, vx, w = [], [], [], []
        for g, c in zip(geoms, rec["point"][idx, n + k, :2]):
            ci, cl = g.p_B[3 * oc.i : 3 * oc.i + 2], g.p_B[3 * oc.l : 3 * oc.l + 2]
            ui_m.append(_angle(c - ci) - g.p_B[3 * oc.i + 2])
            ul_m.append(_angle(c - cl) - g.p_B[3 * oc.l + 2])
            P = ci - ri * g.n_O[k]  # on the line of centres
            rel = _relative_motion(P, ci, _disc_point_velocity(g, oc.i, P), _disc_point_velocity(g, oc.l, P))
            vx.append(rel[0])
            w.append(rel[1])
        ui_m, ul_m = np.unwrap(ui_m), np.unwrap(ul_m)
        ui_p, ul_p = mt.integrate_planar_contact(mt.Circle(ri), mt.Circle(rl), ui_m[0], ul_m[0], t[idx], vx, w)
        name = f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}"
        for obj, rad, p_, m_ in ((oc.i, ri, ui_p, ui_m), (oc.l, rl, ul_p, ul_m)):
            arc = f"{name}: arc on {grasp.objects[obj].name} (disc on disc)"
            rows.append(_arc_row(arc, rad * (p_ - p_[0]), rad * (m_ - m_[0]), model))
        curves[name] = (t[idx], ri * (ui_p - ui_p[0]), ri * (ui_m - ui_m[0]))
    return rows, curves


def centroid_offset_rows(r: Run, t_from: float) -> list[Row]:
    """Hydroelastic: how far each finger patch's centroid lies from the
    geometric contact point along the pad, against the patch's radius
    a = sqrt(2 r d - d^2) (d: the disc's depth in the pad)."""
    ts, log = r.ts, r.log
    rec = unpack(log["recorder"].T)
    t = log["t"]
    idx = np.flatnonzero((t >= t_from) & rec["present"][:, : ts.grasp.n].all(axis=1))
    rows = []
    for j, fc in enumerate(ts.grasp.finger_contacts):
        rad = ts.grasp.objects[fc.object].radius
        off, a = [], []
        for k in idx:
            g = ts.estimator.geometry(r.states[k])
            off.append((rec["point"][k, j, :2] - g.contact_W[j]) @ g.pad_dir[j])
            depth = pad_depth(g, j, fc.object, rad)
            a.append(np.sqrt(max(2 * rad * depth - depth**2, 0.0)))
        name = f"{ts.hand.fingers[j].name}-{ts.grasp.objects[fc.object].name}"
        rows.append(
            series_row(
                "contact_kinematics",
                f"{name}: patch centroid from the geometric contact point (< patch radius)",
                np.zeros(len(off)),
                off,
                tolerance=float(np.min(a)),
                unit="m",
                contact_model=f"{r.sc.plant.contact_model}, Drake's patch centroid",
                note="rolling resistance of the compliant patch; Montana's point is the patch's geometric centre",
            )
        )
    return rows


def ellipse_rows(contact_model: str, duration: float) -> tuple[list[Row], dict]:
    """The ellipse released at ELLIPSE_TILT rocks; Montana's planar eqs.
    (ellipse on a line) integrated from its motion against the contact point
    (Drake's for point contact, the geometric lowest point for hydroelastic,
    whose centroid shifts, see centroid_offset_rows) in the ellipse's
    parameter u (f = (a cos u, b sin u)) and along the ground."""
    a, b, _ = ELLIPSE
    t, X, rec = ellipse_run(contact_model, duration)
    keep = _first_stretch(np.flatnonzero((t >= 0.02) & rec["present"][:, 0]))
    ell, ground = mt.Ellipse(a, b), mt.Line((-1.0, 0.0))
    uB_m, uF_m, vx, w = [], [], [], []
    for k in keep:
        x, y, ph, vxo, vyo, wo = X[k]
        Rm = np.array([[np.cos(ph), -np.sin(ph)], [np.sin(ph), np.cos(ph)]])
        n_body = Rm.T @ np.array([0.0, -1.0])  # outward normal of the lowest point, in the body
        u_geo = np.arctan2(b * n_body[1], a * n_body[0])  # the normal of f(u) is along (b cos u, a sin u)
        c_geo = Rm @ ell.point(u_geo) + np.array([x, y])
        if contact_model == "point":
            cb = Rm.T @ (rec["point"][k, 0, :2] - np.array([x, y]))
            uB_m.append(np.arctan2(cb[1] / b, cb[0] / a))
            uF_m.append(-rec["point"][k, 0, 0])
        else:
            uB_m.append(u_geo)
            uF_m.append(-c_geo[0])
        tB = Rm @ ell.tangent_normal(u_geo)[0]
        d = c_geo - np.array([x, y])
        vx.append((np.array([vxo, vyo]) + wo * np.array([-d[1], d[0]])) @ tB)
        w.append(wo)
    uB_m, uF_m = np.unwrap(uB_m), np.array(uF_m)
    uB_p, uF_p = mt.integrate_planar_contact(ell, ground, uB_m[0], uF_m[0], t[keep], vx, w)
    model = _where(contact_model, contact_model == "point")
    rows = [
        _arc_row("ellipse on the ground: travel along the ground", uF_p - uF_p[0], uF_m - uF_m[0], model),
        _arc_row(
            "ellipse on the ground: ellipse parameter u",
            uB_p - uB_p[0],
            uB_m - uB_m[0],
            model,
            unit="rad",
            abs_tol=KINEMATICS_ABS_TOL / b,
        ),
    ]
    return rows, {"ellipse": (t[keep], uF_p - uF_p[0], uF_m - uF_m[0])}
