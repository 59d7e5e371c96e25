"""`rolldrake validate`: Drake runs of the paper's grasps, each compared with
what the analysis predicts (docs/assumptions.md, "Validation: theory against
simulation"). Every comparison is a `Row` (topic, name, predicted, measured,
tolerance, passed); `run_validation` writes validation.json, validation.md
and plots.

Topics: contact_kinematics (Montana's eqs. 31-34 integrated from the
simulated relative motion against Drake's contact points), motion (eq. 6),
contact_force (eq. 11 against Drake's contact force), condition_1 (Table I
(b) against (c), fingers locked), condition_3 (Table I (a) against (c),
commanded drops), ideal_model (the paper's k_d = 0 on bilateral rolling
constraints, `ideal.py`, and in Drake's contact)."""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import montana as mt
from ..analysis.constraints import object_inertia
from .recorder import ContactRecorder, unpack
from .scenario import Move, Scenario, load_scenario
from .tracking import TrackingSystem, make_tracking_diagram, simulate_tracking

TOPICS = ("contact_kinematics", "motion", "contact_force", "condition_1", "condition_3", "ideal_model")

#: the finding attached to a failing hydroelastic row of the ideal_model topic
HYDRO_ROLLING = ("hydroelastic patches resist rolling (their centroids lead the geometric contact points, see contact_kinematics): "
                 "the discs roll down the locked pads slower than the rigid model's 2/3 g")
HYDRO_FINDING = ("hydroelastic patches resist rolling (their centroids lead the geometric contact points by millimetres, "
                 "see contact_kinematics), a torque the rigid model has not: the error leaves the linear dynamics")


@dataclass
class Row:
    """One comparison. For a time series, `predicted` and `measured` are the
    two signals at the sample where the measured one is largest, and `error`
    is the largest difference over the run, which `tolerance` bounds."""

    topic: str
    name: str
    predicted: float
    measured: float
    tolerance: float
    passed: bool
    error: float | None = None
    unit: str = ""
    contact_model: str = ""
    note: str = ""
    # a failure explained as a finding about the theory or the simulator (docs/assumptions.md)
    finding: str = ""


def series_row(topic, name, predicted, measured, tolerance, unit, model, note="") -> Row:
    predicted, measured = np.asarray(predicted, float), np.asarray(measured, float)
    k = int(np.argmax(np.abs(measured)))
    err = float(np.max(np.abs(predicted - measured)))
    return Row(topic, name, float(predicted[k]), float(measured[k]), float(tolerance), bool(err <= tolerance), err, unit, model, note)


# ---------------------------------------------------------------- runs


def recorder_ports(builder, plant, scene_graph, hand, grasp):
    """make_tracking_diagram's extra_ports: a ContactRecorder of every finger
    contact (force on the object) and object contact (force on object i)."""
    pairs = [(hand.objects[fc.object].body, f.distal) for f, fc in zip(hand.fingers, grasp.finger_contacts)]
    pairs += [(hand.objects[oc.i].body, hand.objects[oc.l].body) for oc in grasp.object_contacts]
    rec = builder.AddNamedSystem("contact recorder", ContactRecorder(plant, scene_graph, pairs))
    builder.Connect(plant.get_contact_results_output_port(), rec.contact_results_input)
    return {"recorder": rec.contacts_output}


def make_validation_diagram(sc: Scenario | None = None, force: bool = False) -> TrackingSystem:
    """The diagram `validate` runs for each grasp: the tracking diagram
    (`make_tracking_diagram`) with a contact recorder logged alongside."""
    return make_tracking_diagram(sc if sc is not None else validation_scenario(), force=force, extra_ports=recorder_ports)


def validation_scenario(contact_model: str = "point", duration: float | None = None) -> Scenario:
    """The Fig. 6 run (models/scenarios/fig6.yaml), logged every 4 ms."""
    sc = load_scenario(None, contact_model)
    sc.log_period = 0.004
    if duration is not None:
        sc.duration = duration
    return sc


@dataclass
class Run:
    ts: TrackingSystem
    sc: Scenario
    log: dict
    failure: str | None
    wall: float
    states: np.ndarray = field(default=None)  # full plant states (samples x nx)


def run(sc: Scenario, force: bool = False) -> Run:
    wall = time.perf_counter()
    ts = make_validation_diagram(sc, force)
    result = simulate_tracking(ts, sc, progress=False)
    log = result.log
    nq = ts.plant.num_positions()
    X = np.zeros((len(log["t"]), nq + ts.plant.num_velocities()))
    X[:, ts.hand.finger_q] = log["q"]
    X[:, ts.hand.object_q] = log["p_B"].reshape(len(log["t"]), -1)
    X[:, nq:] = log["v"]
    return Run(ts, sc, log, result.failure, time.perf_counter() - wall, X)


def _finger_point_velocity(g, hand, j, P):
    """Velocity of finger j's distal link at world point P and its angular rate."""
    a, b = hand.start[j], hand.start[j + 1]
    w = g.theta_dot[a:b]
    d = P - g.o[a:b]
    return np.array([-(w * d[:, 1]).sum(), (w * d[:, 0]).sum()]), float(w.sum())


def _disc_point_velocity(g, i, P):
    p, v = g.p_B[3 * i : 3 * i + 3], g.pdot_B[3 * i : 3 * i + 3]
    d = P - p[:2]
    return v[:2] + v[2] * np.array([-d[1], d[0]]), float(v[2])


def _angle(v):
    return float(np.arctan2(v[1], v[0]))


# ---------------------------------------------------------------- contact kinematics


def contact_kinematics_rows(r: Run, t_from: float, source: str = "drake") -> tuple[list[Row], dict]:
    """Each finger contact (disc on a pad: circle on a line) and each object
    contact (disc on disc): the contact coordinates integrated from Montana's
    planar eqs. 31-32, driven by the simulated relative motion, against the
    coordinates of the contact point: Drake's (source "drake": the point
    contact's point, a patch's centroid) or the geometry's ("geometry": the
    foot of the perpendicular from the disc centre to the pad, the point on
    the line of centres). Errors as arc lengths [m]."""
    ts, log, model = r.ts, r.log, r.sc.plant.contact_model
    rec = unpack(log["recorder"].T)
    if source == "geometry":
        rec["point"] = rec["point"].copy()
        for k, x in enumerate(r.states):
            g = ts.estimator.geometry(x)
            rec["point"][k, : ts.grasp.n, :2] = g.contact_W
            for c, oc in enumerate(ts.grasp.object_contacts):
                rec["point"][k, ts.grasp.n + c, :2] = g.p_B[3 * oc.i : 3 * oc.i + 2] - ts.grasp.objects[oc.i].radius * g.n_O[c]
    where = "Drake's contact point" if source == "drake" else "geometric contact point"
    model = f"{model}, {where}"
    t = log["t"]
    keep = (t >= t_from) & rec["present"].all(axis=1)
    idx = np.flatnonzero(keep)
    idx = idx[: np.argmax(np.diff(np.r_[idx, -9]) != 1) + 1]  # the first unbroken stretch
    grasp, hand = ts.grasp, ts.hand
    geoms = [ts.estimator.geometry(x) for x in r.states[idx]]
    rows, curves = [], {}
    pad = mt.Line((-1.0, 0.0))  # u_F = -s: along the distal x axis, outward normal +y
    for j, fc in enumerate(grasp.finger_contacts):
        i, rad = fc.object, grasp.objects[fc.object].radius
        disc = mt.Circle(rad)
        uB_m, uF_m, vx, w = [], [], [], []
        for g, c in zip(geoms, rec["point"][idx, j, :2]):
            centre, phi = g.p_B[3 * i : 3 * i + 2], g.p_B[3 * i + 2]
            uB_m.append(_angle(c - centre) - phi)
            uF_m.append(-(c - g.pad_origin[j]) @ g.pad_dir[j])
            P = g.contact_W[j]
            a = _angle(P - centre)
            tB = np.array([-np.sin(a), np.cos(a)])
            vB, wB = _disc_point_velocity(g, i, P)
            vF, wF = _finger_point_velocity(g, hand, j, P)
            vx.append((vB - vF) @ tB)
            w.append(wB - wF)
        uB_m, uF_m = np.unwrap(uB_m), np.array(uF_m)
        uB_p, uF_p = mt.integrate_planar_contact(disc, pad, uB_m[0], uF_m[0], t[idx], vx, w)
        name = f"{hand.fingers[j].name}-{grasp.objects[i].name}"
        tol_s = _kinematics_tolerance(uF_m - uF_m[0], r)
        rows.append(series_row("contact_kinematics", f"{name}: travel along the pad (disc on a line)", uF_p - uF_p[0], uF_m - uF_m[0], tol_s, "m", model))
        rows.append(series_row("contact_kinematics", f"{name}: arc on the disc", rad * (uB_p - uB_p[0]), rad * (uB_m - uB_m[0]), _kinematics_tolerance(rad * (uB_m - uB_m[0]), r), "m", model))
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
            a = _angle(P - ci)
            tB = np.array([-np.sin(a), np.cos(a)])
            vi, wi = _disc_point_velocity(g, oc.i, P)
            vl, wl = _disc_point_velocity(g, oc.l, P)
            vx.append((vi - vl) @ tB)
            w.append(wi - wl)
        ui_m, ul_m = np.unwrap(ui_m), np.unwrap(ul_m)
        ui_p, ul_p = mt.integrate_planar_contact(mt.Circle(ri), mt.Circle(rl), ui_m[0], ul_m[0], t[idx], vx, w)
        name = f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}"
        for obj, rad, p_, m_ in ((oc.i, ri, ui_p, ui_m), (oc.l, rl, ul_p, ul_m)):
            meas = rad * (m_ - m_[0])
            rows.append(series_row("contact_kinematics", f"{name}: arc on {grasp.objects[obj].name} (disc on disc)", rad * (p_ - p_[0]), meas, _kinematics_tolerance(meas, r), "m", model))
        curves[name] = (t[idx], ri * (ui_p - ui_p[0]), ri * (ui_m - ui_m[0]))
    return rows, curves


#: absolute part of the contact-kinematics tolerance [m]: Drake's contact point
#: moves with the penetration (point contact: up to 0.3 mm deep, the point is
#: the middle of it; hydroelastic: the patch centroid) - docs/assumptions.md
KINEMATICS_ABS_TOL = 2e-5
#: relative part: the rolling radius of a compliant contact differs from the
#: geometric one by about the penetration over the radius (0.3 mm / 0.1 m)
KINEMATICS_REL_TOL = 0.02


def _kinematics_tolerance(measured, r: Run) -> float:
    return KINEMATICS_ABS_TOL + KINEMATICS_REL_TOL * float(np.max(np.abs(measured)))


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
            normal = np.array([-g.pad_dir[j][1], g.pad_dir[j][0]])
            depth = rad - (g.p_B[3 * fc.object : 3 * fc.object + 2] - g.pad_origin[j]) @ normal
            a.append(np.sqrt(max(2 * rad * depth - depth**2, 0.0)))
        name = f"{ts.hand.fingers[j].name}-{ts.grasp.objects[fc.object].name}"
        rows.append(series_row("contact_kinematics", f"{name}: patch centroid from the geometric contact point (< patch radius)",
                               np.zeros(len(off)), off, float(np.min(a)), "m", f"{r.sc.plant.contact_model}, Drake's patch centroid",
                               "rolling resistance of the compliant patch; Montana's point is the patch's geometric centre"))  # fmt: skip
    return rows


# ---------------------------------------------------------------- an ellipse rocking on the ground

#: semi-axes [m] of the rocking ellipse (an ellipsoid moving in its a-b plane), its mass [kg], start tilt [rad]
ELLIPSE = (0.1, 0.05, 0.05)
ELLIPSE_MASS, ELLIPSE_TILT = 1.0, 0.3


def make_ellipse_diagram(contact_model: str = "point", log_period: float = 0.004):
    """An ellipsoid on a PlanarJoint (x, y, phi; semi-axes ELLIPSE, the first
    two in the plane) on a rigid ground box whose top is y = 0, friction 1,
    gravity -y; its state and a ContactRecorder of the pair logged.
    Returns (diagram, plant, body, loggers)."""
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        Box,
        Ellipsoid,
        ProximityProperties,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import (
        AddMultibodyPlant,
        CoulombFriction,
        MultibodyPlantConfig,
    )
    from pydrake.multibody.tree import PlanarJoint, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder

    from .builders import add_loggers

    builder = DiagramBuilder()
    cfg = MultibodyPlantConfig(time_step=0.001, contact_model=contact_model, discrete_contact_approximation="sap", sap_near_rigid_threshold=0.1)
    plant, scene_graph = AddMultibodyPlant(cfg, builder)
    a, b, c = ELLIPSE
    body = plant.AddRigidBody("ellipse", SpatialInertia.SolidEllipsoidWithMass(ELLIPSE_MASS, a, b, c))
    plant.AddJoint(PlanarJoint("ellipse_planar", plant.world_frame(), body.body_frame()))
    props = ProximityProperties()
    AddContactMaterial(10.0, 1e5, CoulombFriction(1.0, 1.0), props)
    AddCompliantHydroelasticProperties(0.2 * b, 5e6, props)
    plant.RegisterCollisionGeometry(body, RigidTransform(), Ellipsoid(a, b, c), "ellipse", props)
    plant.RegisterVisualGeometry(body, RigidTransform(), Ellipsoid(a, b, c), "ellipse_visual", [0.2, 0.45, 0.8, 0.9])
    ground = ProximityProperties()
    AddContactMaterial(10.0, 1e5, CoulombFriction(1.0, 1.0), ground)
    AddRigidHydroelasticProperties(ground)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0.0, -0.05, 0.0]), Box(1.0, 0.1, 0.2), "ground", ground)
    plant.mutable_gravity_field().set_gravity_vector([0.0, -9.81, 0.0])
    plant.Finalize()
    rec = builder.AddNamedSystem("contact recorder", ContactRecorder(plant, scene_graph, [(body, plant.world_body())]))
    builder.Connect(plant.get_contact_results_output_port(), rec.contact_results_input)
    loggers = add_loggers(builder, {"state": plant.get_state_output_port(), "recorder": rec.contacts_output}, log_period)
    diagram = builder.Build()
    diagram.set_name("rolldrake_ellipse_rocking")
    return diagram, plant, body, loggers


def ellipse_rows(contact_model: str, duration: float) -> tuple[list[Row], dict]:
    """The ellipse released at ELLIPSE_TILT rocks; Montana's planar eqs.
    (ellipse on a line) integrated from its motion against the contact point
    (Drake's for point contact, the geometric lowest point for hydroelastic,
    whose centroid shifts, see centroid_offset_rows) in the ellipse's
    parameter u (f = (a cos u, b sin u)) and along the ground."""
    from pydrake.systems.analysis import Simulator

    a, b, _ = ELLIPSE
    diagram, plant, body, loggers = make_ellipse_diagram(contact_model)
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    phi = ELLIPSE_TILT
    plant.SetPositions(ctx, [0.0, np.sqrt(a**2 * np.sin(phi) ** 2 + b**2 * np.cos(phi) ** 2), phi])
    sim.AdvanceTo(duration)
    root = sim.get_context()
    t = loggers["state"].FindLog(root).sample_times()
    X = loggers["state"].FindLog(root).data().T
    rec = unpack(loggers["recorder"].FindLog(root).data())
    keep = np.flatnonzero((t >= 0.02) & rec["present"][:, 0])
    keep = keep[: np.argmax(np.diff(np.r_[keep, -9]) != 1) + 1]  # the first unbroken stretch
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
    where = "Drake's contact point" if contact_model == "point" else "geometric contact point"
    model = f"{contact_model}, {where}"
    rows = [
        series_row("contact_kinematics", "ellipse on the ground: travel along the ground", uF_p - uF_p[0], uF_m - uF_m[0],
                   KINEMATICS_ABS_TOL + KINEMATICS_REL_TOL * np.max(np.abs(uF_m - uF_m[0])), "m", model),
        series_row("contact_kinematics", "ellipse on the ground: ellipse parameter u", uB_p - uB_p[0], uB_m - uB_m[0],
                   KINEMATICS_ABS_TOL / b + KINEMATICS_REL_TOL * np.max(np.abs(uB_m - uB_m[0])), "rad", model),
    ]  # fmt: skip
    return rows, {"ellipse": (t[keep], uF_p - uF_p[0], uF_m - uF_m[0])}


# ---------------------------------------------------------------- motion (eq. 6)

#: tolerance of eq. 6 beyond the compliance [m/s]: the pure-rolling
#: constraint holds up to slip (measured below 0.3 mm/s); the rigid model's
#: other neglect, the rate at which each compliant contact's depth changes,
#: is measured and added sample by sample (docs/assumptions.md)
MOTION_TOL = 2e-3


def depths(r: Run) -> np.ndarray:
    """Depth of every contact (samples x (n + r)) from the geometry: a disc
    in its pad (radius minus centre-to-pad distance), two discs (sum of the
    radii minus the distance of the centres)."""
    ts, grasp = r.ts, r.ts.grasp
    out = []
    for x in r.states:
        g = ts.estimator.geometry(x)
        row = []
        for j, fc in enumerate(grasp.finger_contacts):
            ny = np.array([-g.pad_dir[j][1], g.pad_dir[j][0]])
            row.append(grasp.objects[fc.object].radius - (g.p_B[3 * fc.object : 3 * fc.object + 2] - g.pad_origin[j]) @ ny)
        for oc in grasp.object_contacts:
            d = g.p_B[3 * oc.i : 3 * oc.i + 2] - g.p_B[3 * oc.l : 3 * oc.l + 2]
            row.append(grasp.objects[oc.i].radius + grasp.objects[oc.l].radius - np.linalg.norm(d))
        out.append(row)
    return np.array(out)


def _bounded_row(topic, name, predicted, measured, tol, unit, model, note="") -> Row:
    """series_row with a tolerance per sample (passed when every error is within its own)."""
    predicted, measured, tol = (np.asarray(a, float) for a in (predicted, measured, tol))
    err = np.abs(predicted - measured)
    k, worst = int(np.argmax(np.abs(measured))), int(np.argmax(err / tol))
    return Row(topic, name, float(predicted[k]), float(measured[k]), float(tol[worst]), bool(np.all(err <= tol)), float(err[worst]), unit, model, note)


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
        LF_meas.append(np.concatenate([_finger_point_velocity(g, ts.hand, j, g.contact_W[j])[0] for j in range(ts.grasp.n)]))
    pB_pred, pB_meas, LF_pred, LF_meas = map(np.array, (pB_pred, pB_meas, LF_pred, LF_meas))
    note = f"tolerance {MOTION_TOL * 1e3:g} mm/s + the sum of the contacts' depth rates (measured; the fastest {depth_rate.max() * 1e3:.1f} mm/s)"
    rows = []
    for c in free:
        unit = "m/s" if c % 3 != 2 else "m/s (rad/s x r)"
        rows.append(_bounded_row("motion", f"eq. 6 p_B-dot = B zeta-dot: {names[c]}-dot (not in zeta)", pB_pred[:, c], pB_meas[:, c], tol, unit, model, note))
    for j in range(ts.grasp.n):
        sp_pred, sp_meas = LF_pred[:, 2 * j : 2 * j + 2], LF_meas[:, 2 * j : 2 * j + 2]
        err = np.linalg.norm(sp_pred - sp_meas, axis=1)
        kmax, worst = int(np.argmax(np.linalg.norm(sp_meas, axis=1))), int(np.argmax(err / tol))
        rows.append(Row("motion", f"eq. 6 p_LF-dot = L zeta-dot: finger {ts.hand.fingers[j].name} contact-point speed",
                        float(np.linalg.norm(sp_pred[kmax])), float(np.linalg.norm(sp_meas[kmax])), float(tol[worst]),
                        bool(np.all(err <= tol)), float(err[worst]), "m/s", model, note))  # fmt: skip
    return rows


# ---------------------------------------------------------------- contact force (eq. 11)

#: tolerance of eq. 11: a fraction of the largest force between the objects
#: plus an absolute part (docs/assumptions.md: eq. 11 assumes D_O p_B-ddot +
#: D_O-dot p_B-dot = 0, a compliant contact's depth accelerates)
FORCE_REL_TOL, FORCE_ABS_TOL = 0.05, 0.3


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
        D_O = geo.D_O
        S = D_O @ Minv @ D_O.T
        f_CO = np.linalg.solve(S, -D_O @ Minv @ w_F + D_O @ Minv @ h_B - DOdot @ geo.pdot_B)  # (11)
        pred.append(f_CO)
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
        tol = FORCE_ABS_TOL + FORCE_REL_TOL * float(np.max(np.abs(fn_m)))
        name = f"{grasp.objects[oc.i].name}-{grasp.objects[oc.l].name}"
        rows.append(series_row("contact_force", f"eq. 11 force between {name}: normal", fn_p, fn_m, tol, "N", model))
        rows.append(series_row("contact_force", f"eq. 11 force between {name}: tangential", ft_p, ft_m, tol, "N", model))
        curves[name] = (t[idx], fn_p, fn_m, ft_p, ft_m)
    return rows, curves


# ---------------------------------------------------------------- Condition 1 (Table I (b) against (c))

#: how far each pad starts inside its disc in the locked-finger runs [m], per
#: contact model: the squeeze that lets friction act (hydroelastic discs are
#: softer: 18 N press them about 1.5 mm in, measured in the Fig. 6 run)
LOCK_SQUEEZE = {"point": 3e-4, "hydroelastic": 4e-3}
#: Condition 1 tolerance on the accelerations [fraction of g]: the compliant
#: contacts let the discs sag and ring while the squeeze settles
LOCK_TOL = 0.05


def _kernel_acceleration(grasp, gravity) -> tuple[np.ndarray, np.ndarray]:
    """The rigid model with the fingers' contact points fixed: the objects can
    move only in Ker [D_LB; D_O] (Condition 1 fails when it is not {0});
    Lagrange's equations along it give p_B-ddot = K (K^T M_B K)^-1 K^T F_g
    from rest (rolling constraints do no work). Returns (p_B-ddot, K)."""
    from ..analysis.constraints import constraint_matrices

    cm = constraint_matrices(grasp)
    _, s, Vt = np.linalg.svd(cm.D_B)
    K = Vt[np.sum(s > 1e-9 * s.max()) :].T
    M = object_inertia(grasp)
    F = np.concatenate([[o.mass * gravity[0], o.mass * gravity[1], 0.0] for o in grasp.objects])
    if K.shape[1] == 0:
        return np.zeros(3 * grasp.m), K
    return K @ np.linalg.solve(K.T @ M @ K, K.T @ F), K


def locked_run(grasp_name: str, duration: float, contact_model: str = "point") -> tuple[Run, np.ndarray]:
    """Grasp `grasp_name` (a generated hand), each pad started LOCK_SQUEEZE
    (of the contact model) inside its disc, every finger joint locked (Joint.Lock) and gravity on:
    the fingers' contact points stay fixed. Returns the run and the
    accelerations of the object coordinates fitted over it (p = p0 + a t^2 / 2)."""
    from pydrake.systems.analysis import SimulatorStatus

    from .tracking import collect_log, make_simulator

    sc = Scenario(grasp=f"package://rolldrake/grasps/{grasp_name}.yaml", control_period=0.004)
    sc.plant.contact_model = contact_model
    sc.duration, sc.log_period = duration, 0.004
    sc.slip_threshold = sc.divergence_error = 1.0  # report, do not stop
    ts = make_validation_diagram(sc, force=True)
    simulator = make_simulator(ts, sc)
    root = simulator.get_mutable_context()
    ctx = ts.plant.GetMyMutableContextFromRoot(root)
    q = ts.plant.GetPositions(ctx).copy()
    p_B = q[ts.hand.object_q]
    for f, fc in zip(ts.hand.fingers, ts.grasp.finger_contacts):
        c, u = p_B[3 * fc.object : 3 * fc.object + 2], fc.direction
        q[f.q] = f.pad_tangent_ik(c + (ts.grasp.objects[fc.object].radius - LOCK_SQUEEZE[contact_model]) * u, -u, q[f.q])
    ts.plant.SetPositions(ctx, q)
    ts.plant.SetVelocities(ctx, np.zeros(ts.plant.num_velocities()))
    for f in ts.hand.fingers:
        for name in f.joints:
            ts.plant.GetJointByName(name, f.distal.model_instance()).Lock(ctx)
    wall = time.perf_counter()
    status = simulator.AdvanceTo(duration)
    failure = status.message() if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition else None
    log = collect_log(ts, root)
    nq = ts.plant.num_positions()
    X = np.zeros((len(log["t"]), nq + ts.plant.num_velocities()))
    X[:, ts.hand.finger_q] = log["q"]
    X[:, ts.hand.object_q] = log["p_B"].reshape(len(log["t"]), -1)
    X[:, nq:] = log["v"]
    r = Run(ts, sc, log, failure, time.perf_counter() - wall, X)
    t = log["t"]
    p = log["p_B"].reshape(len(t), -1)
    A = np.c_[np.ones_like(t), 0.5 * t**2]
    accel = np.linalg.lstsq(A, p - p[0], rcond=None)[0][1]
    return r, accel


def condition_1_rows(duration: float, models=("point",)) -> tuple[list[Row], dict]:
    """Table I (b) fails Condition 1: with the fingers held still both discs
    still descend, rolling on the pads and on each other, with the
    acceleration the rigid model gives along Ker [D_LB; D_O]; (c) passes:
    the same test leaves its discs in place."""
    rows, curves = [], {}
    g = 9.81
    for name, model in ((n, m) for m in models for n in ("fig3b", "fig3c")):
        r, accel = locked_run(name, duration, model)
        pred, K = _kernel_acceleration(r.ts.grasp, r.sc.gravity)
        model = r.sc.plant.contact_model
        verdict = "fails" if K.shape[1] else "holds"
        moves = float(np.max(np.abs(accel[1::3])) > 2 * LOCK_TOL * g)
        rows.append(Row("condition_1", f"{name} (Condition 1 {verdict}, dim Ker = {K.shape[1]}): fingers locked, the discs move (1) or stay (0)",
                        float(K.shape[1] > 0), moves, 0.0, bool(moves == float(K.shape[1] > 0)), None, "", model,
                        f"largest fitted |y-ddot| {np.max(np.abs(accel[1::3])):.3g} m/s^2 (moving: above {2 * LOCK_TOL * g:.3g}); {r.failure or 'no failure'}"))  # fmt: skip
        for i, o in enumerate(r.ts.grasp.objects):
            ok = abs(accel[3 * i + 1] - pred[3 * i + 1]) <= LOCK_TOL * g
            row = Row("condition_1", f"{name} (Condition 1 {verdict}, dim Ker = {K.shape[1]}): fingers locked, {o.name}.y-ddot",
                      float(pred[3 * i + 1]), float(accel[3 * i + 1]), LOCK_TOL * g, bool(ok),
                      float(abs(accel[3 * i + 1] - pred[3 * i + 1])), "m/s^2", model,
                      r.failure or f"fitted over {r.log['t'][-1]:.2f} s; rigid model along Ker [D_LB; D_O]")  # fmt: skip
            if not ok and model != "point" and K.shape[1] and r.failure is None:
                row.finding = HYDRO_ROLLING
            rows.append(row)
        curves[name if model == "point" else f"{name} {model}"] = (r.log["t"], r.log["p_B"][:, :, 1])
    return rows, curves


# ---------------------------------------------------------------- Condition 3 (Table I (a) against (c))

#: the commanded moves: left.y falls over [C3_START, C3_START + C3_T] along a
#: minimum-jerk profile (peak acceleration 5.77 delta / T^2) peaking at these
#: fractions of g downwards: (a) can follow the first, not the second
C3_START, C3_T, C3_PEAKS = 0.1, 0.1, (0.3, 1.0)


def _min_normal_force_needed(grasp, zeta_ddot: np.ndarray, gravity, cap: float = 1e3) -> float:
    """The rigid model at the grasp's configuration: the largest over contact
    forces inside the friction cones (eq. 16-18, every edge lambda >= 0) that
    produce p_B-ddot = B zeta-ddot against gravity (eq. 19 with h_B = -m g)
    of the smallest normal force; -inf when no such force exists (some
    contact would have to pull)."""
    from pydrake.solvers import MathematicalProgram, Solve

    from ..analysis.cones import contact_cones
    from ..analysis.report import analyze

    rep = analyze(grasp)
    cones = contact_cones(grasp)
    D_B = rep.matrices.D_B
    F_g = np.concatenate([[o.mass * gravity[0], o.mass * gravity[1], 0.0] for o in grasp.objects])
    rhs = rep.M_B @ rep.motion.B @ zeta_ddot - F_g
    from ..analysis.cones import block_diag

    A = D_B.T @ block_diag(cones)
    prog = MathematicalProgram()
    lam = prog.NewContinuousVariables(A.shape[1])
    s = prog.NewContinuousVariables(1)[0]
    prog.AddLinearEqualityConstraint(A, rhs, lam)
    prog.AddBoundingBoxConstraint(0.0, cap, lam)  # inside the cones: every edge pushes
    prog.AddBoundingBoxConstraint(-cap, cap, s)
    start = 0
    for V in cones:  # planar edges have unit normal components: a contact's normal force is the sum of its multipliers
        prog.AddLinearConstraint(sum(lam[start : start + V.shape[1]]) - s >= 0.0)
        start += V.shape[1]
    prog.AddLinearCost(-s)
    res = Solve(prog)
    return float(res.GetSolution(s)) if res.is_success() else -np.inf


def need_text(need: float, cap: float = 1e3) -> str:
    if need >= cap:
        return "unbounded (an internal force raises every normal force)"
    return "none (a contact would have to pull)" if not np.isfinite(need) else f"{need:.3g} N"


def condition_3_rows(duration: float, models=("point",)) -> tuple[list[Row], dict]:
    """Table I (a) fails Condition 3, (c) passes it: both (generated hands,
    gravity on, the squeeze QP at every control step) are commanded left.y
    down with a minimum-jerk peak of C3_PEAKS g. The rigid model predicts
    whether some contact force inside the cones produces the move's peak
    accelerations (the smallest normal force it can keep; -inf: a contact
    would have to pull); the run shows whether it ends without a failure
    (contact lost, slip, ...)."""
    from .builders import minimum_jerk_moves

    rows, curves = [], {}
    for name, model, peak_g in ((n, m, p) for m in models for n in ("fig3a", "fig3c") for p in C3_PEAKS):
        delta = -peak_g * 9.81 * C3_T**2 / 5.7735
        sc = Scenario(grasp=f"package://rolldrake/grasps/{name}.yaml", moves=[Move("left.y", delta, C3_START, C3_START + C3_T)])
        sc.plant.contact_model = model
        sc.duration, sc.log_period = duration, 0.004
        sc.control_period = sc.internal_force.period = 0.004  # eq. 25 at 250 Hz, the squeeze at every control step
        r = run(sc, force=True)
        zeta = r.ts.zeta
        iy = zeta.index("left.y")
        traj = minimum_jerk_moves(np.zeros(len(zeta)), zeta, sc.moves, sc.duration)
        acc = np.array([traj.EvalDerivative(t, 2)[:, 0] for t in np.linspace(C3_START, C3_START + C3_T, 101)])
        need = min(_min_normal_force_needed(r.ts.grasp, acc[k], r.sc.gravity) for k in (int(np.argmin(acc[:, iy])), int(np.argmax(acc[:, iy]))))
        window = (r.log["t"] >= C3_START) & (r.log["t"] <= C3_START + C3_T + 0.05)
        fmin = float(np.min(r.log["f_normal"][window])) if window.any() else 0.0
        kept = r.failure is None
        verdict = "holds" if r.ts.report.condition_3 else "fails"
        rows.append(Row("condition_3", f"{name} (Condition 3 {verdict}): left.y down {-delta * 100:.2g} cm, peak {peak_g:g} g; followed (1) or not (0)",
                        float(need > 0), float(kept), 0.0, bool((need > 0) == kept), None, "", r.sc.plant.contact_model,
                        f"rigid model's best smallest normal force {need_text(need)} at the peak accelerations; "
                        f"simulated smallest normal force {fmin:.3g} N; {r.failure or 'no failure'}"))  # fmt: skip
        if r.ts.report.I_I == 0 and need > 0 and kept:  # no internal force: the rigid model's forces are unique
            tol = FORCE_ABS_TOL + FORCE_REL_TOL * need
            rows.append(Row("condition_3", f"{name}: smallest normal force during that move (unique: I_I = 0)", float(need), fmin, tol,
                            bool(abs(need - fmin) <= tol), float(abs(need - fmin)), "N", r.sc.plant.contact_model))  # fmt: skip
        curves[f"{name}, {peak_g:g} g" + ("" if model == "point" else f", {model}")] = (r.log["t"], r.log["zeta"][:, iy], r.log["zeta_d"][:, iy])
    return rows, curves


# ---------------------------------------------------------------- the suite


@dataclass
class Settings:
    """Durations [s] of the suite's runs (`quick` shortens them for tests)."""

    fig6: float = 1.0
    ellipse: float = 1.0
    locked: float = 0.1
    condition_3: float = 0.3
    ideal: float = 1.0
    models: tuple[str, ...] = ("point", "hydroelastic")
    condition_models: tuple[str, ...] = ("point", "hydroelastic")  # of the Condition 1 and 3 runs

    @classmethod
    def quick(cls) -> Settings:
        return cls(fig6=0.3, ellipse=0.3, locked=0.06, condition_3=0.25, ideal=0.2, condition_models=("point",))


def run_suite(settings: Settings | None = None, topics=TOPICS, progress=None) -> tuple[list[Row], dict]:
    """Every topic's rows and the curves for the plots."""
    st = settings or Settings()
    say = progress or (lambda msg: None)
    rows, curves = [], {}
    t_from = 0.02  # settle_time: the squeeze presses the pads in first
    need_fig6 = {"contact_kinematics", "motion", "contact_force", "ideal_model"} & set(topics)
    fig6_runs = {}
    for model in st.models if need_fig6 else ():
        say(f"Fig. 6 run, {model} contact ({st.fig6:g} s)")
        r = fig6_runs[model] = run(validation_scenario(model, st.fig6))
        if r.failure:
            rows.append(Row("contact_kinematics", f"Fig. 6 run ({model}) ends without failure", 1.0, 0.0, 0.0, False, None, "", model, r.failure))
            continue
        if "contact_kinematics" in topics:
            source = "drake" if model == "point" else "geometry"
            rk, ck = contact_kinematics_rows(r, t_from, source)
            rows += rk
            curves[f"kinematics {model}"] = ck
            if model != "point":
                rows += centroid_offset_rows(r, t_from)
        if "motion" in topics:
            rows += motion_rows(r, t_from)
        if "contact_force" in topics:
            rf, cf = contact_force_rows(r, t_from)
            rows += rf
            curves[f"force {model}"] = cf
    if "contact_kinematics" in topics:
        for model in st.models:
            say(f"rocking ellipse, {model} contact ({st.ellipse:g} s)")
            re_, ce = ellipse_rows(model, st.ellipse)
            rows += re_
            curves[f"ellipse {model}"] = ce
    if "condition_1" in topics:
        say(f"Table I (b) and (c), fingers locked ({st.locked:g} s)")
        r1, c1 = condition_1_rows(st.locked, st.condition_models)
        rows += r1
        curves["condition_1"] = c1
    if "condition_3" in topics:
        say(f"Table I (a) and (c), left.y dropped at 0.3 g and 1 g ({st.condition_3:g} s)")
        r3, c3 = condition_3_rows(st.condition_3, st.condition_models)
        rows += r3
        curves["condition_3"] = c3
    if "ideal_model" in topics:
        say(f"the ideal model (bilateral rolling) and Drake with k_d = 0 ({st.ideal:g} s)")
        ri, ci = ideal_model_rows(st.ideal, {m: fig6_runs[m] for m in st.models if m in fig6_runs})
        rows += ri
        curves["ideal_model"] = ci
    return rows, curves


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)
    return f"{x:.4g}"


def validation_markdown(rows: list[Row]) -> str:
    lines = ["| topic | name | contact | predicted | measured | largest error | tolerance | unit | passed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for w in rows:
        verdict = "yes" if w.passed else ("no (finding)" if w.finding else "**no**")
        lines.append(f"| {w.topic} | {w.name} | {w.contact_model} | {_fmt(w.predicted)} | {_fmt(w.measured)} | {_fmt(w.error)} | "
                     f"{_fmt(w.tolerance)} | {w.unit} | {verdict} |")  # fmt: skip
    notes = [f"- {w.topic} ({w.contact_model}){'' if w.topic in ('motion', 'contact_kinematics') else ', ' + w.name}: {w.note}" for w in rows if w.note]
    notes += [f"- finding ({w.contact_model}): {w.finding}" for w in rows if w.finding and not w.passed]
    n_ok, n_found = sum(w.passed for w in rows), sum((not w.passed) and bool(w.finding) for w in rows)
    head = f"# Validation: theory against simulation\n\n{n_ok} of {len(rows)} rows pass; {n_found} fail as explained findings.\n\n"
    return head + "\n".join(lines) + ("\n\nNotes:\n\n" + "\n".join(dict.fromkeys(notes)) if notes else "") + "\n"


def plot_validation(curves: dict, out_dir: Path) -> list[str]:
    """contact_kinematics.png, contact_force.png, condition_1.png, condition_3.png (those with data)."""
    from .plots import plt

    written = []
    kin = [(k, v) for k, v in curves.items() if k.startswith(("kinematics", "ellipse"))]
    if kin:
        fig, axes = plt.subplots(1, len(kin), figsize=(5 * len(kin), 3.6), squeeze=False)
        for ax, (key, cur) in zip(axes[0], kin):
            for name, (t, pred, meas) in cur.items():
                (ln,) = ax.plot(t, 1e3 * meas, lw=2, alpha=0.5, label=f"{name} (simulated)")
                ax.plot(t, 1e3 * pred, "--", color=ln.get_color(), lw=1, label=f"{name} (Montana)")
            ax.set_title(f"contact travel, {key}", fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("travel [mm]")
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out_dir / "contact_kinematics.png", dpi=110)
        plt.close(fig)
        written.append("contact_kinematics.png")
    force = [(k, v) for k, v in curves.items() if k.startswith("force")]
    if force:
        fig, axes = plt.subplots(1, len(force), figsize=(5 * len(force), 3.6), squeeze=False)
        for ax, (key, cur) in zip(axes[0], force):
            for name, (t, fn_p, fn_m, ft_p, ft_m) in cur.items():
                ax.plot(t, fn_m, lw=2, alpha=0.5, label=f"{name} normal (Drake)")
                ax.plot(t, fn_p, "k--", lw=1, label=f"{name} normal (eq. 11)")
                ax.plot(t, ft_m, lw=2, alpha=0.5, label=f"{name} tangential (Drake)")
                ax.plot(t, ft_p, "k:", lw=1, label=f"{name} tangential (eq. 11)")
            ax.set_title(f"force between the objects, {key.split()[1]} contact", fontsize=9)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("[N]")
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out_dir / "contact_force.png", dpi=110)
        plt.close(fig)
        written.append("contact_force.png")
    if "condition_1" in curves:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for name, (t, y) in curves["condition_1"].items():
            for k in range(y.shape[1]):
                ax.plot(t, 1e3 * (y[:, k] - y[0, k]), label=f"{name}, object {k + 1}")
        t = next(iter(curves["condition_1"].values()))[0]
        ax.plot(t, -0.5 * 1e3 * 9.81 * 2 / 3 * t**2, "k--", lw=1, label="rigid model, (b): -g/3 t^2")
        ax.set_title("fingers locked: object heights", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("y - y(0) [mm]")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out_dir / "condition_1.png", dpi=110)
        plt.close(fig)
        written.append("condition_1.png")
    if "condition_3" in curves:
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for name, (t, y, yd) in curves["condition_3"].items():
            (ln,) = ax.plot(t, 1e3 * y, label=f"{name}")
            ax.plot(t, 1e3 * yd, "--", color=ln.get_color(), lw=1)
        ax.set_title("left.y commanded down (dashed) and simulated", fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("left.y [mm]")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out_dir / "condition_3.png", dpi=110)
        plt.close(fig)
        written.append("condition_3.png")
    if "ideal_model" in curves:
        cur = curves["ideal_model"]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        t, e, pred, fn = cur["ideal"]
        for c in range(e.shape[1]):
            s_ = 100.0 if c == 2 else 1e3  # phi as mm of a 0.1 m rim
            (ln,) = axes[0].plot(t, s_ * e[:, c], lw=2, alpha=0.5, label=f"zeta {c + 1} ideal model" + (" (x r)" if c == 2 else ""))
            axes[0].plot(t, s_ * pred[:, c], "k--", lw=1)
        for key in [k for k in cur if k.startswith("drake")]:
            tt, ed, _ = cur[key]
            axes[0].plot(tt, 1e3 * ed[:, 1], ":", lw=1.5, label=f"zeta 2, {key.split()[1]} contact + internal force")
        axes[0].set_title("errors: k_d = 0 ideal model, linear dynamics (dashed)", fontsize=9)
        axes[0].set_xlabel("t [s]")
        axes[0].set_ylabel("[mm]")
        axes[0].legend(fontsize=6)
        for k in range(fn.shape[1]):
            axes[1].plot(t, fn[:, k], label=f"contact {k + 1}")
        axes[1].axhline(0.0, color="k", lw=0.8)
        axes[1].set_title("ideal model, k_d = 0: normal forces (negative: pulls)", fontsize=9)
        axes[1].set_xlabel("t [s]")
        axes[1].set_ylabel("[N]")
        axes[1].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out_dir / "ideal_model.png", dpi=110)
        plt.close(fig)
        written.append("ideal_model.png")
    return written


def run_validation(out_dir, quick: bool = False, progress=None) -> list[Row]:
    """Run the suite and write validation.json, validation.md and the plots into out_dir."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    st = Settings.quick() if quick else Settings()
    wall = time.perf_counter()
    rows, curves = run_suite(st, progress=progress)
    plots = plot_validation(curves, out_dir)
    doc = {
        "quick": quick,
        "settings": asdict(st),
        "passed": sum(w.passed for w in rows),
        "findings": sum((not w.passed) and bool(w.finding) for w in rows),
        "failed": sum((not w.passed) and not w.finding for w in rows),
        "wall_time": time.perf_counter() - wall,
        "plots": plots,
        "rows": [{k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in asdict(w).items()} for w in rows],
    }
    (out_dir / "validation.json").write_text(json.dumps(doc, indent=2) + "\n")
    (out_dir / "validation.md").write_text(validation_markdown(rows))
    return rows


# ---------------------------------------------------------------- the paper's own model (k_d = 0)

#: tolerance of the ideal model against the linear error dynamics, a fraction
#: of each component's initial error: eq. 26 leaves out B-dot zeta-dot
IDEAL_TOL = 0.03
#: the same for Drake's contact with the internal-force command: the 4 ms
#: sampled controller alone moves the error by up to 6 % of the initial
#: error (measured in the ideal model), compliance and the squeeze add to it
DRAKE_TOL = 0.15


def linear_error(t, d0, kp, kv) -> np.ndarray:
    """delta-zeta of delta'' + K_V delta' + K_P delta = 0 from delta(0) = d0,
    delta'(0) = 0 (samples x components); eq. 25-26 with an exact model."""
    out = np.empty((len(t), len(d0)))
    for c, (d, p, v) in enumerate(zip(d0, kp, kv)):
        s, w2 = v / 2, p - v * v / 4
        if w2 > 0:
            w = np.sqrt(w2)
            out[:, c] = d * np.exp(-s * t) * (np.cos(w * t) + s / w * np.sin(w * t))
        else:
            w = np.sqrt(-w2) if w2 < 0 else 0.0
            out[:, c] = d * np.exp(-s * t) * ((np.cosh(w * t) + s / w * np.sinh(w * t)) if w > 0 else (1 + s * t))
    return out


def ideal_model_rows(duration: float, drake_runs: dict) -> tuple[list[Row], dict]:
    """The Fig. 6 scenario with k_d = 0 on IdealRollingPlant (bilateral
    rolling, eq. 25 at every evaluation) against the linear error dynamics;
    the same k_d = 0 in Drake's contact (predicted to fail when the ideal
    model's finger forces pull); Drake with the internal-force command
    (`drake_runs`: contact model -> the Fig. 6 Run) against the same dynamics."""
    from .ideal import make_ideal_diagram, simulate_ideal
    from .scenario import gains_of

    rows, curves = [], {}
    sc = validation_scenario("point", duration)
    sc.internal_force.mode, sc.control_period = "none", 0.0
    parts = make_ideal_diagram(sc)
    t, X, zd, lam = simulate_ideal(parts, sc)
    zeta = parts["zeta"]
    kp, kv = gains_of(sc, zeta)
    d0 = np.array([sc.initial_error.get(z, 0.0) for z in zeta])
    z = parts["estimator"].zeta_of(X.T).T
    pred = linear_error(t, d0, kp, kv)
    for c, name in enumerate(zeta):
        rows.append(series_row("ideal_model", f"ideal model, k_d = 0: delta {name} against the linear error dynamics", pred[:, c], z[:, c] - zd[:, c],
                               IDEAL_TOL * abs(d0[c]), "rad" if name.endswith("phi") else "m", "bilateral (ideal)"))  # fmt: skip
    nq = parts["plant"].num_positions()
    drift = max(np.abs(parts["ideal"].G_phi(x[:nq])[1]).max() for x in X)
    rows.append(Row("ideal_model", "ideal model: largest separation of a rolling contact (drift)", 0.0, float(drift), 1e-6, bool(drift <= 1e-6), float(drift), "m", "bilateral (ideal)"))
    grasp = parts["grasp"]
    fn = []
    for x, l in zip(X, lam):
        g = parts["estimator"].geometry(x)
        L = l.reshape(-1, 2)
        fn.append([-(L[j] @ g.u[j]) for j in range(grasp.n)] + [L[grasp.n + k] @ g.n_O[k] for k in range(grasp.r)])
    fn = np.array(fn)
    k_min = np.unravel_index(np.argmin(fn), fn.shape)
    curves["ideal"] = (t, z - zd, pred, fn)
    # k_d = 0 in Drake's contact
    scd = validation_scenario("point", duration)
    scd.internal_force.mode = "none"
    rd = run(scd)
    ok = rd.failure is None
    rows.append(Row("ideal_model", "Drake point contact, k_d = 0: followed (1) or not (0)", float(fn.min() >= 0), float(ok), 0.0,
                    bool((fn.min() >= 0) == ok), None, "", "point",
                    f"the ideal model's smallest finger normal force is {fn.min():.3g} N (contact {k_min[1] + 1}, t = {t[k_min[0]]:.3f} s): "
                    f"{'it pulls, one-sided contact cannot' if fn.min() < 0 else 'it pushes'}; Drake: {rd.failure or 'no failure'}"))  # fmt: skip
    for model, r in drake_runs.items():
        if r.failure:
            continue
        tt = r.log["t"]
        e = r.log["zeta"] - r.log["zeta_d"]
        pr = linear_error(tt, d0, kp, kv)
        for c, name in enumerate(zeta):
            row = series_row("ideal_model", f"Drake, internal-force command: delta {name} against the linear error dynamics", pr[:, c], e[:, c],
                             DRAKE_TOL * abs(d0[c]), "rad" if name.endswith("phi") else "m", model)  # fmt: skip
            if not row.passed and model != "point":
                row.finding = HYDRO_FINDING
            rows.append(row)
        curves[f"drake {model}"] = (tt, e, pr)
    return rows, curves
