"""The paper's own model: the hand and objects with every rolling contact as a
bilateral equality constraint (Section VIII-B treats rolling so), written
independently of the controller's reduced model: the plant's free-body
dynamics (mass matrix, bias, gravity, actuation from the MultibodyPlant) with
the constraint forces solved for at every derivative evaluation,

    [M   G^T] [v-dot  ]   [B u + tau_g - C v                        ]
    [G   0  ] [-lambda] = [-G-dot v - 2 alpha G v - alpha^2 phi(q)  ],

G the Jacobian of the contact-point velocity differences (disc minus pad,
object i minus object l, world x and y), phi the separation along each normal
(Baumgarte drift correction, DRIFT_RATE). lambda are the forces the pads and
objects exert; they may pull."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

#: Baumgarte rate alpha [1/s] of the drift correction (critically damped, 10 ms)
DRIFT_RATE = 100.0


class IdealRollingPlant(LeafSystem):
    """Continuous state x = [q; v] of `plant` (a finalized MultibodyPlant of
    the hand and discs; only its kinematics and dynamics are used). Input
    `actuation` (the plant's actuators); outputs `state` and `constraint_force`
    (lambda: world (x, y) force on the object at each finger contact, then on
    object i at each object contact)."""

    def __init__(self, plant, hand, grasp):
        super().__init__()
        self._plant, self._hand, self._grasp = plant, hand, grasp
        self._ctx = plant.CreateDefaultContext()
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._B = plant.MakeActuationMatrix()
        self._k = 2 * (grasp.n + grasp.r)
        self.DeclareContinuousState(self._nq, self._nv, 0)
        self.actuation_input = self.DeclareVectorInputPort("actuation", plant.num_actuators())
        self.state_output = self.DeclareVectorOutputPort(
            "state", self._nq + self._nv, self._calc_state, {self.all_state_ticket()}
        )
        self.constraint_force_output = self.DeclareVectorOutputPort(
            "constraint_force", self._k, self._calc_lambda, {self.all_sources_ticket()}
        )

    # -- geometry
    def _points(self, q):
        """For each constraint: (body A, point on A (world), body B, normal n (world, into A), gap)."""
        plant, ctx, hand, g = self._plant, self._ctx, self._hand, self._grasp
        plant.SetPositions(ctx, q)
        out = []
        for f, fc in zip(hand.fingers, g.finger_contacts):
            disc = hand.objects[fc.object]
            X = plant.EvalBodyPoseInWorld(ctx, f.distal)
            ny = X.rotation().matrix()[:, 1]
            c = plant.EvalBodyPoseInWorld(ctx, disc.body).translation()
            P = c - disc.radius * ny
            out.append((disc.body, P, f.distal, ny, (P - X.translation()) @ ny))
        for oc in g.object_contacts:
            bi, bl = hand.objects[oc.i], hand.objects[oc.l]
            ci = plant.EvalBodyPoseInWorld(ctx, bi.body).translation()
            cl = plant.EvalBodyPoseInWorld(ctx, bl.body).translation()
            d = ci - cl
            n = d / np.linalg.norm(d)
            out.append((bi.body, ci - bi.radius * n, bl.body, n, np.linalg.norm(d) - bi.radius - bl.radius))
        return out

    def G_phi(self, q):
        """G (2(n+r) x nv): rows = world x, y of v_A(P) - v_B(P); phi: separation along each normal."""
        plant, ctx = self._plant, self._ctx
        pts = self._points(q)
        W = plant.world_frame()
        G = np.zeros((self._k, self._nv))
        phi = np.zeros(self._k)
        for c, (A, P, Bb, n, gap) in enumerate(pts):
            for sign, body in ((1.0, A), (-1.0, Bb)):
                p_body = plant.EvalBodyPoseInWorld(ctx, body).inverse().multiply(P)
                J = plant.CalcJacobianTranslationalVelocity(
                    ctx, JacobianWrtVariable.kV, body.body_frame(), p_body, W, W
                )
                G[2 * c : 2 * c + 2] += sign * J[:2]
            phi[2 * c : 2 * c + 2] = gap * n[:2]
        return G, phi

    def _solve(self, context):
        x = context.get_continuous_state_vector().CopyToVector()
        q, v = x[: self._nq], x[self._nq :]
        u = self.actuation_input.Eval(context)
        G, phi = self.G_phi(q)
        eps = 1e-6
        Gdot_v = (
            (self.G_phi(q + eps * v)[0] - self.G_phi(q - eps * v)[0]) @ v / (2 * eps)
        )  # q-dot = v for planar and revolute joints
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        M = plant.CalcMassMatrix(ctx)
        rhs_f = self._B @ u + plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx)
        a = DRIFT_RATE
        rhs_c = -Gdot_v - 2 * a * (G @ v) - a * a * phi
        k = self._k
        KKT = np.block([[M, G.T], [G, np.zeros((k, k))]])
        sol = np.linalg.lstsq(KKT, np.r_[rhs_f, rhs_c], rcond=1e-12)[0]
        return v, sol[: self._nv], -sol[self._nv :]

    def DoCalcTimeDerivatives(self, context, derivatives):
        v, vdot, _ = self._solve(context)
        derivatives.get_mutable_vector().SetFromVector(np.r_[v, vdot])

    def _calc_state(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def _calc_lambda(self, context, output):
        output.SetFromVector(self._solve(context)[2])


def make_ideal_diagram(sc, force: bool = False):
    """The Fig. 6 assembly on the ideal plant: ZetaEstimator, desired
    trajectory and the eq. 25 controller (the scenario's internal-force
    mode; the paper's k_d = 0 is mode "none") driving IdealRollingPlant
    instead of Drake's contact. Returns a dict of the parts."""
    from pydrake.systems.framework import DiagramBuilder

    from rolldrake.simulation.runs.builders import (
        add_desired_trajectory,
        add_loggers,
        add_plant_with_hand_and_objects,
        load_run_grasp,
    )
    from rolldrake.simulation.scenario import gains_of
    from rolldrake.simulation.systems.controller import RollingController
    from rolldrake.simulation.systems.estimator import ZetaEstimator

    grasp, report = load_run_grasp(sc, force)
    zeta = report.motion.zeta
    model_builder = DiagramBuilder()  # holds the MultibodyPlant whose kinematics and dynamics the ideal plant uses
    plant, _, hand = add_plant_with_hand_and_objects(model_builder, sc, grasp)
    builder = DiagramBuilder()
    ideal = builder.AddNamedSystem("ideal_rolling_plant", IdealRollingPlant(plant, hand, grasp))
    est = builder.AddNamedSystem("zeta_estimator", ZetaEstimator(plant, hand, grasp, zeta))
    builder.Connect(ideal.state_output, est.state_input)
    zeta_nominal = report.motion.E_B @ np.concatenate([np.r_[o.position, 0.0] for o in grasp.objects])
    desired = add_desired_trajectory(builder, zeta_nominal, zeta, sc.moves, sc.duration)
    kp, kv = gains_of(sc, zeta)
    ctrl = builder.AddNamedSystem(
        "eq25_controller",
        RollingController(plant, hand, grasp, kp, kv, sc.internal_force, sc.self_motion, sc.control_period),
    )
    builder.Connect(ideal.state_output, ctrl.state_input)
    builder.Connect(est.geometry_output, ctrl.geometry_input)
    builder.Connect(desired.get_output_port(), ctrl.desired_input)
    builder.Connect(ctrl.tau_output, ideal.actuation_input)
    loggers = add_loggers(
        builder,
        {
            "state": ideal.state_output,
            "zeta_desired": desired.get_output_port(),
            "constraint_force": ideal.constraint_force_output,
        },
        sc.log_period,
    )
    diagram = builder.Build()
    diagram.set_name("rolldrake_ideal")
    return {
        "diagram": diagram,
        "ideal": ideal,
        "plant": plant,
        "hand": hand,
        "grasp": grasp,
        "report": report,
        "zeta": zeta,
        "zeta_nominal": zeta_nominal,
        "estimator": est,
        "controller": ctrl,
        "loggers": loggers,
        "model_builder": model_builder,
    }


def simulate_ideal(parts, sc, max_step: float = 1e-3):
    """Run the ideal diagram from the scenario's starting state (as the
    tracking run's); returns (t, states (samples x nx), zeta_d, lambda)."""
    from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

    from rolldrake.simulation.plant.initial import initial_state, object_poses

    zeta = parts["zeta"]
    err = np.array([sc.initial_error.get(z, 0.0) for z in zeta])
    x0 = initial_state(
        parts["plant"], parts["hand"], parts["grasp"], object_poses(parts["grasp"], zeta, parts["zeta_nominal"] + err)
    )
    sim = Simulator(parts["diagram"])
    ResetIntegratorFromFlags(sim, "runge_kutta3", max_step)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    root = sim.get_mutable_context()
    parts["ideal"].GetMyMutableContextFromRoot(root).SetContinuousState(x0)
    sim.Initialize()
    sim.AdvanceTo(sc.duration)
    from rolldrake.simulation.runs.base import logged_samples

    t, L = logged_samples(parts["loggers"], root)
    return t, L["state"].T, L["zeta_desired"][: len(zeta)].T, L["constraint_force"].T
