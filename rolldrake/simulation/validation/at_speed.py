"""Condition 3 at speed: the velocity term b of eqs. 10 and 20 in Drake.

Two discs pressed together by two fingers along their line of centres, the
pair spinning rigidly at Omega about its midpoint (zeta-dot of
`spin_zeta_dot`, D_O p_B-dot = 0). At rest eq. 11 gives the object contact
the finger force F, so it holds at any speed the rest model is asked about;
at speed b = -D_O-dot p_B-dot (h_B = 0 for discs) takes the centripetal force
out of it: f_CO = F - m R Omega^2 (the hand value; `predicted_object_force`
gets it from eq. 11 with `constraints.velocity_terms`), and the contact
leaves above Omega* = sqrt(F / (m R)). The Drake runs push each disc with F
towards the other's centre (an applied force through its centre, the
fingers' line of action) and start the pair spinning at 0.8 and 1.25 Omega*.

Rows (topic condition_3): at each speed, the contact leaves (1) or holds (0)
as predicted at speed (the rest prediction is "holds" at both); the object
contact force of the run against eq. 11 evaluated on the run's logged states
(`force_along`) at 0.8 Omega*. Condition 3 itself is evaluated at the state
too (`analyze` with the state): its verdict is the note's, the rows test the
b it adds (docs/decisions/condition-3-at-speed.md)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    ContactModel,
    DiscreteContactApproximation,
    ExternallyAppliedSpatialForce,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from rolldrake.analysis.constraints import constraint_matrices, object_inertia, velocity_terms
from rolldrake.analysis.forces import dependency
from rolldrake.analysis.grasp import Grasp, grasp_from_dict, with_zeta_dot
from rolldrake.analysis.report import analyze
from rolldrake.simulation.plant.objects import ContactParameters, add_discs
from rolldrake.simulation.validation.rows import Row, outcome_row, series_row

RADIUS, MASS = 0.1, 1.0  # m, kg: each disc
SQUEEZE = 1.0  # N: F, each finger's push along the line of centres
SPEEDS = (0.8, 1.25)  # of Omega*
#: the contact has left when the centres are this much farther apart than 2 R [m]: 1 % of R, 100 times the
#: compliant penetration at F (F / k = 1e-5 m with the point stiffness 1e5 N/m)
GAP_LEFT = 1e-3
#: s. Each step moves the centres along straight lines, so the rims drift apart by about R Omega^2 dt per
#: second (6e-5 m/s at 0.8 Omega*, 1e-4 s): within the 0.1 s run the 7 um the pair starts pressed in is
#: not used up; at the suite's 1 ms it is within 0.01 s and the contact chatters between 0 and 1 N
TIME_STEP = 1e-4
#: tolerance [N] of the 0.8 Omega* force row (predicted 0.36 N). Budget: the penetration delta = f / k
#: (7e-6 m) shortens d = 2 R by 4e-5 of it: 2e-5 N; the fingers' force direction, computed at the start of
#: each step, lags by Omega dt = 2.5e-4 rad: 2e-8 N; the drift above changes the force by < 1e-4 N (the
#: run: 4e-5 N); the first 10 ms (the start's transient) are left out. Sum < 2e-4 N; the tolerance is
#: ten times it, 2e-3 N (0.6 % of the force)
FORCE_TOL = 2e-3
#: the same as terms: the three estimates and the factor ten over their sum (the estimates are bounds read
#: off one run, not derived for every state)
FORCE_BUDGET = {
    "penetration": 2e-5,
    "force direction lag": 2e-8,
    "position drift": 1e-4,
    "margin to ten times their sum": FORCE_TOL - (2e-5 + 2e-8 + 1e-4),
}


def pair_dict(angle: float = 0.0) -> dict:
    """The grasp at the pair's angle (the line of centres from left to right at `angle` rad)."""
    u = np.array([np.cos(angle), np.sin(angle)])
    a = float(np.degrees(angle))
    return {
        "dimension": 2,
        "friction": 0.5,
        "objects": [
            {"name": "left", "radius": RADIUS, "mass": MASS, "position": list(-RADIUS * u)},
            {"name": "right", "radius": RADIUS, "mass": MASS, "position": list(RADIUS * u)},
        ],
        "finger_contacts": [
            {"finger": "f1", "object": "left", "angle_deg": a + 180.0},
            {"finger": "f2", "object": "right", "angle_deg": a},
        ],
        "object_contacts": [["left", "right"]],
        "zeta": ["left.x", "left.y", "left.phi", "right.y"],
    }


def pair_grasp(angle: float = 0.0) -> Grasp:
    return grasp_from_dict(pair_dict(angle), source="<at_speed pair>")


def critical_speed() -> float:
    """Omega* [rad/s]: F = m R Omega^2, each centre on a circle of radius R."""
    return float(np.sqrt(SQUEEZE / (MASS * RADIUS)))


def spin_zeta_dot(omega: float) -> dict:
    """zeta-dot of the rigid spin at omega about the midpoint (line of centres along x)."""
    return {"left.x": 0.0, "left.y": -RADIUS * omega, "left.phi": omega, "right.y": RADIUS * omega}


def predicted_object_force(grasp: Grasp, p_B_dot: np.ndarray, squeeze: float = SQUEEZE) -> float:
    """Eq. 11: the normal force [N] of the object contact (positive: pushing) with every
    finger pushing `squeeze` along its normal, at object velocities p_B-dot."""
    cm = constraint_matrices(grasp)
    h_B, DOdot_pB = velocity_terms(grasp, p_B_dot)
    A, b = dependency(cm.D_LB, cm.D_O, object_inertia(grasp), h_B, DOdot_pB)
    f_CB = np.concatenate([-squeeze * fc.direction for fc in grasp.finger_contacts])
    nb = f_CB.size
    f_CO = np.linalg.solve(A[:, nb:], b - A[:, :nb] @ f_CB)
    return float(f_CO[:2] @ grasp.object_contact_points(0)[2])


def force_along(log: dict) -> np.ndarray:
    """Eq. 11 at each logged state: the grasp at the pair's logged angle, p_B-dot as logged."""
    out = []
    for q, v in zip(log["q"], log["v"]):
        d = q[3:5] - q[0:2]
        out.append(predicted_object_force(pair_grasp(float(np.arctan2(d[1], d[0]))), v))
    return np.array(out)


class _Fingers(LeafSystem):
    """Each disc pushed with F towards the other's centre, through its own centre."""

    def __init__(self, plant, bodies, joints):
        super().__init__()
        self._idx = [j.position_start() for j in joints]
        self._bodies = [b.index() for b in bodies]
        self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareAbstractOutputPort(
            "forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]), self._calc
        )

    def _calc(self, context, out):
        x = self.get_input_port(0).Eval(context)
        c = [x[k : k + 2] for k in self._idx]
        forces = []
        for me, other in ((0, 1), (1, 0)):
            u = (c[other] - c[me]) / np.linalg.norm(c[other] - c[me])
            f = ExternallyAppliedSpatialForce()
            f.body_index = self._bodies[me]
            f.p_BoBq_B = np.zeros(3)
            f.F_Bq_W = SpatialForce(np.zeros(3), np.r_[SQUEEZE * u, 0.0])
            forces.append(f)
        out.set_value(forces)


def spin_run(omega: float, duration: float) -> dict:
    """Drake, point contact, no gravity: the pair started in the rigid spin at omega.
    Logs t, q and v (x, y, phi of left then right), the gap |c_l - c_r| - 2 R and the object contact force."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=TIME_STEP)
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    plant.set_contact_model(ContactModel.kPoint)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    bj = add_discs(plant, pair_grasp(), ContactParameters())
    plant.Finalize()
    fingers = builder.AddSystem(_Fingers(plant, [b for b, _ in bj], [j for _, j in bj]))
    builder.Connect(plant.get_state_output_port(), fingers.get_input_port(0))
    builder.Connect(fingers.get_output_port(0), plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    zd = spin_zeta_dot(omega)
    # started pressed in by the rigid model's force (k of the two rims in series), not at zero penetration
    half = 0.5 * max(SQUEEZE - MASS * RADIUS * omega**2, 0.0) / (0.5 * ContactParameters().point_stiffness)
    for (_, joint), x, vy in ((bj[0], -RADIUS + half, zd["left.y"]), (bj[1], RADIUS - half, zd["right.y"])):
        joint.set_translation(pc, [x, 0.0])
        joint.set_rotation(pc, 0.0)
        joint.set_translational_velocity(pc, [0.0, vy])
        joint.set_angular_velocity(pc, omega)
    log = {k: [] for k in ("t", "q", "v", "gap", "force", "depth")}
    idx = [j.position_start() for _, j in bj]
    vdx = [j.velocity_start() for _, j in bj]
    for t in np.arange(TIME_STEP, duration + 0.5 * TIME_STEP, TIME_STEP):
        sim.AdvanceTo(float(t))
        q, v = plant.GetPositions(pc), plant.GetVelocities(pc)
        cr = plant.get_contact_results_output_port().Eval(pc)
        infos = [cr.point_pair_contact_info(k) for k in range(cr.num_point_pair_contacts())]
        f = sum(abs(i.contact_force() @ i.point_pair().nhat_BA_W) for i in infos)
        log["depth"].append(max([i.point_pair().depth for i in infos], default=0.0))
        log["t"].append(float(t))
        log["q"].append(np.r_[q[idx[0] : idx[0] + 3], q[idx[1] : idx[1] + 3]])
        log["v"].append(np.r_[v[vdx[0] : vdx[0] + 3], v[vdx[1] : vdx[1] + 3]])
        log["gap"].append(float(np.linalg.norm(log["q"][-1][3:5] - log["q"][-1][0:2]) - 2 * RADIUS))
        log["force"].append(float(f))
    return {k: np.array(v) for k, v in log.items()}


def at_speed_rows(duration: float = 0.1, t_from: float = 0.01) -> tuple[list[Row], dict]:
    """The rows of the module docstring and the curves (gap and force against time per speed)."""
    rows, curves = [], {}
    w_star = critical_speed()
    rest = predicted_object_force(pair_grasp(), np.zeros(6))
    c3_rest = "yes" if analyze(pair_grasp()).condition_3 else "no"
    for frac in SPEEDS:
        w = frac * w_star
        g = with_zeta_dot(pair_grasp(), spin_zeta_dot(w), where="at_speed")
        rep = analyze(g)
        p_dot = rep.motion.B @ np.array([spin_zeta_dot(w)[z] for z in rep.motion.zeta])
        pred = predicted_object_force(g, p_dot)
        log = spin_run(w, duration)
        curves[f"{frac:g} Omega*"] = {"t": log["t"], "gap": log["gap"], "force": log["force"]}
        left = bool(np.max(log["gap"]) > GAP_LEFT)
        title = f"two discs squeezed with {SQUEEZE:g} N spinning at {frac:g} Omega* = {w:.3f} rad/s"
        rows.append(
            outcome_row(
                "condition_3",
                f"{title}: the object contact leaves (1) or holds (0), eq. 11 with b at speed",
                predicted=pred < 0.0,
                measured=left,
                contact_model="point",
                note=f"eq. 11: f_CO {pred:+.3f} N at speed, {rest:+.3f} N at rest (holds); largest gap "
                f"{np.max(log['gap']):.3g} m (left: above {GAP_LEFT:g} m); Condition 3 at the state: "
                f"{'yes' if rep.condition_3 else 'no'} (at rest: {c3_rest})",
            )
        )
        if pred > 0.0:
            k = log["t"] >= t_from
            along = force_along({"q": log["q"][k], "v": log["v"][k]})
            rows.append(
                series_row(
                    "condition_3",
                    f"{title}: object contact force, eq. 11 on the logged states",
                    along,
                    log["force"][k],
                    budget=FORCE_BUDGET,
                    unit="N",
                    contact_model="point",
                    note=f"hand value F - m R Omega^2 = {SQUEEZE - MASS * RADIUS * w**2:.4f} N; from {t_from:g} s "
                    f"(dt {TIME_STEP:g} s)",
                )
            )
    return rows, curves
