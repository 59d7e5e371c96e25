"""Section X as stated: *a horizontal pushing motion of finger links*. Two
flat pads (the finger links), each tangent to its disc at the start, are
driven along x by stiff position control (a prismatic joint per pad, a
PD-controlled actuator of Drake's SAP plant following a ramp x_d(t) = ±v t,
v_d = ±v), not by torques; the discs (equal or unequal) rest on a table and
touch each other. `push_grasp` places the discs and the finger contacts at
given heights relative to the horizontal line through the objects' contact
point; `push_cell(params) -> dict` builds the plant, runs the push and
judges it: did the discs rise, in eq. 6's direction, rolling or sliding
(`rolled_or_slid`, shared with the constant-torque sweep).
docs/decisions/lift-push.md says why these numbers."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

#: Slip threshold [m/s]: a contact whose relative tangential speed exceeds it slides (2 % of the push speed).
SLIP_THRESHOLD = 1e-3
#: A disc counts as rising at a log sample when its y-dot exceeds this [m/s].
RISING_SPEED = 5e-3
#: The share of the rise's samples at which some contact may slide (impacts) before the rise counts as sliding.
SLID_SHARE = 0.1


class InfeasibleStart(Exception):
    """A cell whose finger contact heights cannot be taken (off the disc, or too near the table): the cell's
    outcome, not an error of the sweep."""


@dataclass(frozen=True)
class PushSpec:
    """The prescribed push (ours; docs/decisions/lift-push.md)."""

    speed: float = 0.05  # v [m/s], each pad inward
    distance: float = 0.1  # push distance in radii of the left disc
    kp: float = 1e6  # PD stiffness [N/m]
    kd: float = 500.0  # PD damping [N s/m]
    effort_limit: float = 1000.0  # [N] the actuator's force limit
    pad_mass: float = 0.05  # [kg]
    pad_width: float = 0.006  # [m] thickness of the pad (outwards from its face)
    rise_threshold: float = 0.05  # rose: every disc up by at least this many of its radii at the end
    log_period: float = 0.002
    settle: float = 0.02  # [s] simulated after the push ends


def rolled_or_slid(t, v_B, slip, threshold: float = SLIP_THRESHOLD) -> dict:
    """During the rise (log samples where some disc's y-dot > RISING_SPEED):
    the largest slip speed over the given contacts (columns of `slip`, NaN
    where not touching) per sample; `slid` when more than SLID_SHARE of those
    samples exceed `threshold`, `rolled` otherwise; None without a rise."""
    rising = np.asarray(v_B)[:, :, 1].max(axis=1) > RISING_SPEED
    s = np.nan_to_num(np.asarray(slip, float))
    s = s.max(axis=1) if s.ndim == 2 and s.shape[1] else np.zeros(len(t))
    if not rising.any():
        return {"rise_samples": 0, "slip_p90_rise": None, "slid_share": None, "rolled": None}
    r = s[rising]
    share = float(np.mean(r > threshold))
    return {
        "rise_samples": int(rising.sum()),
        "slip_p90_rise": float(np.percentile(r, 90)),
        "slid_share": share,
        "rolled": bool(share <= SLID_SHARE),
    }


def push_grasp(h1: float, h2: float, radius: float, mass: float, ratio: float, friction: float):
    """The discs on a table (top y = 0), touching: left radius R1 = radius,
    right R2 = ratio R1 (mass scaled by area); the finger contacts on the
    outer sides at heights h1 R1, h2 R1 above the objects' contact point
    (negative: below the line). Returns (grasp, alpha angles [deg]) or
    raises ValueError when a height is off a disc or too near the table."""
    from rolldrake.analysis.grasp import grasp_from_dict
    from rolldrake.analysis.lift import object_contact_point

    R1, R2 = radius, ratio * radius
    c1, c2 = np.array([0.0, R1]), np.array([2.0 * math.sqrt(R1 * R2), R2])
    objs = [
        {"name": "left", "radius": R1, "mass": mass, "position": c1.tolist()},
        {"name": "right", "radius": R2, "mass": mass * ratio**2, "position": c2.tolist()},
    ]
    base = {"dimension": 2, "friction": friction, "objects": objs, "object_contacts": [["left", "right"]]}
    qy = object_contact_point(
        grasp_from_dict(
            base
            | {
                "finger_contacts": [
                    {"finger": "f1", "object": "left", "angle_deg": 180.0},
                    {"finger": "f2", "object": "right", "angle_deg": 0.0},
                ]
            }
        )
    )[1]
    alphas = []
    for name, c, R, h, left in (("f1", c1, R1, h1, True), ("f2", c2, R2, h2, False)):
        s = (qy + h * R1 - c[1]) / R
        if not -0.95 < s < 0.95 or qy + h * R1 < 0.15 * R1:
            raise InfeasibleStart(f"finger {name}: height {h:+g} R1 is off its disc or within 0.15 R1 of the table")
        a = math.degrees(math.pi - math.asin(s) if left else math.asin(s))
        alphas.append(a)
    fcs = [
        {"finger": "f1", "object": "left", "angle_deg": alphas[0]},
        {"finger": "f2", "object": "right", "angle_deg": alphas[1]},
    ]
    return grasp_from_dict(base | {"finger_contacts": fcs}, source="<push cell>"), alphas


def _pad_geometry(c, R, alpha, side, length_up, spec: PushSpec):
    """(centre, angle, length) of the pad box: its inner face tangent to the
    disc at alpha; it reaches length_up above the contact along the tangent
    (the way the contact runs when the disc rises) and down towards the table
    as far as 1 mm above it (at most R/2)."""
    d = np.array([math.cos(alpha), math.sin(alpha)])
    t = np.array([-d[1], d[0]])
    if t[1] < 0 or (abs(t[1]) < 1e-9 and t[0] * side > 0):
        t = -t
    P = c + R * d
    w = spec.pad_width
    low = P[1] + min(0.0, w * d[1]) - 1e-3
    down = min(0.5 * R, low / t[1]) if t[1] > 1e-6 else 0.5 * R
    centre = P + t * (length_up - down) / 2 + d * w / 2
    return centre, math.atan2(t[1], t[0]), length_up + down, P


def push_cell(params: dict) -> dict:
    """One prescribed push: params h1, h2 (finger contact heights above the
    objects' contact line [R1]), friction, ratio (R2/R1), optional scenario
    (the lift scenario for plant, contact and table numbers). A row: the
    rule, eq. 6's y-dot per disc, the rise, rose, eq. 6's direction met,
    rolled/slid and the pads' tracking error."""
    from pydrake.geometry import Box
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from rolldrake.analysis.grasp import GraspError
    from rolldrake.analysis.lift import horizontal_push
    from rolldrake.simulation.plant.lift_hand import DISTAL_COLOR, add_table
    from rolldrake.simulation.plant.objects import add_discs, proximity
    from rolldrake.simulation.runs.base import add_plant, logged_samples, simulate
    from rolldrake.simulation.runs.builders import add_loggers
    from rolldrake.simulation.runs.lift import add_lift_checks
    from rolldrake.simulation.runs.lift_scenario import lift_grasp, load_lift_scenario

    spec = PushSpec(**params.get("spec", {}))
    sc = load_lift_scenario(params.get("scenario"))
    sc.log_period = spec.log_period
    h1, h2, mu, ratio = (float(params[k]) for k in ("h1", "h2", "friction", "ratio"))
    o = lift_grasp(sc).objects[0]
    row = {"h1": h1, "h2": h2, "friction": mu, "ratio": ratio, "rule": bool(h1 < 0 and h2 < 0)}
    try:
        grasp, alphas = push_grasp(h1, h2, o.radius, o.mass, ratio, mu)
    except InfeasibleStart as e:
        return row | {"failure": f"infeasible start: {e}"}
    R1 = o.radius
    D = spec.distance * R1
    T = D / spec.speed
    try:
        push = horizontal_push(grasp, spec.speed)
        vy6 = push.pdot_B[:, 1]
        row |= {"eq6_vy": vy6.tolist(), "eq6_lifts": push.eq6_lifts, "eq6_singular": False}
    except GraspError:  # P1, Q and P2 on one line: L is singular, eq. 6 gives no motion (Condition 1 fails)
        vy6 = None
        row |= {"eq6_vy": None, "eq6_lifts": None, "eq6_singular": True}
    row |= {"alpha1_deg": alphas[0], "alpha2_deg": alphas[1]}

    wall0 = time.perf_counter()
    builder = DiagramBuilder()
    plant, scene_graph = add_plant(builder, sc)
    discs = add_discs(plant, grasp, sc.contact)
    add_table(plant, 0.0, sc.table, sc.contact, 4 * R1)
    inst = plant.AddModelInstance("push")
    pads = []
    for j, (fc, side) in enumerate(zip(grasp.finger_contacts, (1, -1))):
        ob = grasp.objects[fc.object]
        a = math.radians(alphas[j])
        up = min(4.0 * ob.radius, 1.5 * D / max(abs(math.sin(a)), 0.05) + 0.5 * ob.radius)
        centre, ang, length, _ = _pad_geometry(ob.position, ob.radius, a, side, up, spec)
        body = plant.AddRigidBody(f"pad_{fc.finger}", inst, SpatialInertia.SolidSphereWithMass(spec.pad_mass, 0.01))
        X = RigidTransform(RotationMatrix.MakeZRotation(ang), [centre[0], centre[1], 0.0])
        box = Box(length, spec.pad_width, 4 * R1)
        plant.RegisterCollisionGeometry(body, X, box, f"pad_{fc.finger}", proximity(sc.contact, mu))
        plant.RegisterVisualGeometry(body, X, box, f"pad_{fc.finger}_visual", DISTAL_COLOR)
        joint = plant.AddJoint(PrismaticJoint(f"push_{fc.finger}", plant.world_frame(), body.body_frame(), [1, 0, 0]))
        act = plant.AddJointActuator(f"push_{fc.finger}", joint, spec.effort_limit)
        act.set_controller_gains(PdControllerGains(p=spec.kp, d=spec.kd))
        pads.append((body, joint))
    plant.Finalize()
    traj = PiecewisePolynomial.FirstOrderHold([0.0, T, T + spec.settle + 1.0], np.array([[0, D, D], [0, -D, -D]]))
    src = builder.AddNamedSystem("prescribed push", TrajectorySource(traj, output_derivative_order=1))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(inst))

    names = [fc.finger for fc in grasp.finger_contacts]
    finger_pairs = [
        (f"{n}.pad-{ob.name}", pads[j][0], discs[i][0])
        for j, n in enumerate(names)
        for i, ob in enumerate(grasp.objects)
    ]
    monitor, check = add_lift_checks(builder, plant, scene_graph, grasp, discs, finger_pairs, sc)
    object_q = np.array([jt.position_start() + k for _, jt in discs for k in range(3)], np.int64)
    loggers = add_loggers(
        builder, {"state": plant.get_state_output_port(), "contacts": monitor.contacts_output}, sc.log_period
    )
    diagram = builder.Build()

    class _Run:  # the handles base.simulate needs
        pass

    run = _Run()
    run.diagram, run.plant, run.checks, run.loggers, run.visualizer = diagram, plant, check, loggers, None
    x0 = np.zeros(plant.num_multibody_states())
    for (_, jt), ob in zip(discs, grasp.objects):
        x0[jt.position_start() : jt.position_start() + 3] = [ob.position[0], ob.position[1], 0.0]
    root, failure, _ = simulate(run, x0, T + spec.settle)
    t, L = logged_samples(loggers, root)
    x = L["state"]
    nq = plant.num_positions()
    ov = np.array([jt.velocity_start() + k for _, jt in discs for k in range(3)], np.int64)
    p = x[object_q].T.reshape(len(t), 2, 3)
    v = x[nq + ov].T.reshape(len(t), 2, 3)
    qpad = np.array([x[jt.position_start()] for _, jt in pads]).T
    K = len(monitor.names)
    c = L["contacts"]
    slip = c[K : 2 * K].T[:, :-2]  # the pad-disc and disc-disc contacts
    table = c[K - 2 : K].T
    des = np.array([np.clip(t * spec.speed, 0, D), -np.clip(t * spec.speed, 0, D)]).T
    rise = p[-1, :, 1] - p[0, :, 1]
    R = np.array([ob.radius for ob in grasp.objects])
    rose = bool(np.all(rise >= spec.rise_threshold * R)) and failure is None
    moved = np.where(np.abs(rise) >= 0.01 * R, np.sign(rise), 0.0)
    return row | {
        "rise": (rise / R).tolist(),
        "rise_over_eq6": [float(rise[i] / (vy6[i] * T)) if abs(vy6[i]) > 1e-9 else None for i in range(2)]
        if vy6 is not None
        else None,
        "rose": rose,
        "eq6_direction_met": bool(np.all(moved == np.sign(vy6))) if vy6 is not None else None,
        "off_table_end": bool(not (table[-1] > 1e-6).any()),
        "rotation": (p[-1, :, 2] - p[0, :, 2]).tolist(),
        "tracking_error_mm": float(np.abs(qpad - des).max() * 1e3),
        **rolled_or_slid(t, v, slip),
        "max_slip": float(np.nan_to_num(slip).max()),
        "failure": failure or "",
        "wall_time": time.perf_counter() - wall0,
    }
