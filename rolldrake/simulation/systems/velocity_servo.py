"""The joint velocity command of the Section IX experiment as a LeafSystem,
for any planar grasp and fingers of any number of joints:

    theta_dot = K J_F^+ C (zeta_d - zeta)                              (28)
    C = L = D_LB B                                                      (eq. 6)

plus, optionally, the feed-forward variant
theta_dot = J_F^+ C (zeta_d_dot + K (zeta_d - zeta)), and a self-motion
term in the null space of J_F for redundant fingers:
(I - J_F^+ J_F)(-k_0 (theta - theta_0)). J_F = diag J_j (eq. 23) is
block-diagonal, so J_F^+ = diag J_j^+ with J_j^+ = J_j^T (J_j J_j^T)^-1.

The servo itself is Drake's: the plant's PD-controlled joint actuators track
the desired state [theta_ref + integral of theta_dot_cmd, theta_dot_cmd]
(`add_velocity_servo`); no velocity is written into the state. theta_ref =
theta(0) + tau_0 / k_p,servo holds the starting preload: the squeeze the
fingers were closed with before the run, since eq. 28 has no internal-force
term (docs/decisions/experiment-eq28.md)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import DiscreteTimeIntegrator, MatrixGain, Multiplexer

from rolldrake.simulation.numerics.data import Gains, GraspConsts, GraspGeometry, Squeeze, grasp_consts
from rolldrake.simulation.numerics.kernels import contact_components, qp_constraints
from rolldrake.simulation.numerics.smallmat import matvec
from rolldrake.simulation.plant.hand import Hand
from rolldrake.simulation.scenario import ScenarioError
from rolldrake.simulation.systems.joint_estimator import sensed_state_port


class Eq28Gains(NamedTuple):
    """eq. 28's gains: K = diag(k), the feed-forward switch, the self-motion gain k_0."""

    k: np.ndarray  # I_M [1/s]
    feed_forward: bool
    self_motion: float  # k_0 [1/s]


@njit(cache=True, error_model="numpy")
def eq28(x, consts, geom, desired, gains, theta_0):
    """theta_dot_cmd (flat finger joint order) of eq. 28 at plant state x.

    e = K (zeta_d - zeta) (+ zeta_d_dot with feed_forward), the contact-point
    velocities C e = D_LB B e, and per finger theta_dot_j = J_j^+ (C e)_j +
    (I - J_j^+ J_j) z_j with z_j = -k0 (theta_j - theta_0j); J_j = [z x
    (P_j - o_k)]_k, the Jacobian of the finger's material point at the
    contact (D_Fj J_j of eq. 23 in the plane)."""
    consts, geom, gains = GraspConsts(*consts), GraspGeometry(*geom), Eq28Gains(*gains)
    P, o, D_LB, B, zeta = geom.contact_W, geom.o, geom.D_LB, geom.B, geom.zeta
    start, fq = consts.start, consts.fq
    k, feed_forward, k0 = gains.k, gains.feed_forward, gains.self_motion
    I_M = zeta.size
    e = np.empty(I_M)
    for c in range(I_M):
        e[c] = k[c] * (desired[c] - zeta[c])
        if feed_forward:
            e[c] += desired[I_M + c]
    v = matvec(D_LB, matvec(B, e))
    out = np.empty(fq.size)
    for j in range(start.size - 1):
        k0j, k1j = start[j], start[j + 1]
        s = k1j - k0j
        J = np.empty((2, s))
        for a in range(s):
            J[0, a] = -(P[j, 1] - o[k0j + a, 1])
            J[1, a] = P[j, 0] - o[k0j + a, 0]
        A00, A01, A11 = 0.0, 0.0, 0.0
        z = np.empty(s)
        for a in range(s):
            A00 += J[0, a] * J[0, a]
            A01 += J[0, a] * J[1, a]
            A11 += J[1, a] * J[1, a]
            z[a] = -k0 * (x[fq[k0j + a]] - theta_0[k0j + a])
        det = A00 * A11 - A01 * A01
        # r = v_j - J_j z: then theta_dot_j = z + J_j^T (J_j J_j^T)^-1 r = J^+ v_j + (I - J^+ J) z
        r0, r1 = v[2 * j], v[2 * j + 1]
        for a in range(s):
            r0 -= J[0, a] * z[a]
            r1 -= J[1, a] * z[a]
        y0 = (A11 * r0 - A01 * r1) / det
        y1 = (-A01 * r0 + A00 * r1) / det
        for a in range(s):
            out[k0j + a] = z[a] + J[0, a] * y0 + J[1, a] * y1
    return out


class VelocityServo(LeafSystem):
    """Inputs `plant_state`, `geometry` (from ZetaEstimator), `zeta_desired`
    ([zeta_d, zeta_d_dot, zeta_d_ddot]); outputs `theta_dot_cmd` (flat finger
    joint order, sampled every control_period and held), `theta_ref` (the
    preloaded starting posture) and `internal_force` (the preload's
    (normal, tangential) per finger contact). Per-run data is discrete state."""

    def __init__(
        self,
        plant,
        hand: Hand,
        grasp,
        k,
        feed_forward: bool,
        self_motion_gain: float,
        servo_kp: float,
        internal_force,
        control_period: float,
    ):
        super().__init__()
        if not control_period > 0:
            raise ScenarioError("control_period: the velocity servo is sampled, it must be > 0")
        self._consts = grasp_consts(plant, hand, grasp)
        self._fq, self._fv, self._start = self._consts.fq, self._consts.fv, self._consts.start
        self._gains = Eq28Gains(np.asarray(k, float), bool(feed_forward), float(self_motion_gain))
        self._I_M = self._gains.k.size
        self._consts_t, self._gains_t = tuple(self._consts), tuple(self._gains)  # numba types plain tuples faster
        self._servo_kp = float(servo_kp)
        nF, n = int(self._fq.size), len(hand.fingers)
        # for the preload, once at initialization: scratch plant context, the squeeze QP's settings
        self._plant, self._ctx, self._force = plant, plant.CreateDefaultContext(), internal_force
        self._squeeze = Squeeze(
            mu=np.array([fc.friction for fc in grasp.finger_contacts], float),
            mu_O=np.array([oc.friction for oc in grasp.object_contacts], float),
            min_normal=float(internal_force.min_normal_for(grasp)),
            friction_margin=float(internal_force.friction_margin),
            tangential_weight=0.0,
        )
        self.state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.desired_input = self.DeclareVectorInputPort("zeta_desired", 3 * self._I_M)
        self._cmd = self.DeclareDiscreteState(nF)
        self._ref = self.DeclareDiscreteState(nF)
        self._theta_0 = self.DeclareDiscreteState(nF)
        self._f_int = self.DeclareDiscreteState(2 * n)
        self._qp_failures = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._step)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.theta_dot_cmd_output = self.DeclareStateOutputPort("theta_dot_cmd", self._cmd)
        self.theta_ref_output = self.DeclareStateOutputPort("theta_ref", self._ref)
        self.internal_force_output = self.DeclareStateOutputPort("internal_force", self._f_int)

    def command(self, x, geom, desired, theta_0) -> np.ndarray:
        """Eq. 28 at plant state x (flat finger joint order)."""
        return eq28(x, self._consts_t, tuple(geom), desired, self._gains_t, theta_0)

    def preload(self, x, geom, desired):
        """(theta_ref, squeeze, ok): the starting posture plus tau_0 / k_p of
        the servo. tau_0 = J_F^T f_CB - tau_g,F holds the fingers and objects
        at rest: f_CB = W^+ B^T h_B + N_B k (W = B^T D_LB^T, the objects'
        weights) with the smallest k keeping every finger contact and every
        eq. 11 contact between objects >= min_normal and inside the cone of
        friction_margin mu (the squeeze QP of eq. 25's controller,
        `kernels.qp_constraints`, with the fingers' own h left out)."""
        n = self._start.size - 1
        theta = x[self._fq].copy()
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        M, tau_g = plant.CalcMassMatrix(ctx), plant.CalcGravityGeneralizedForces(ctx)
        if self._force.mode != "qp":
            return theta - tau_g[self._fv] / self._servo_kp, np.zeros(2 * n), True
        tau_g_B = tau_g.copy()
        tau_g_B[self._fv] = 0.0  # f_CB carries the objects' weights only
        dyn = np.vstack([M, np.zeros_like(tau_g), tau_g_B])  # [M; C v = 0; tau_g,B]
        held = np.r_[desired[: self._I_M], np.zeros(2 * self._I_M)]
        g = geom
        at_rest = g._replace(
            theta_dot=np.zeros_like(g.theta_dot), pdot_B=np.zeros_like(g.pdot_B), zeta_dot=np.zeros_like(g.zeta_dot)
        )
        zero = np.zeros(self._I_M)
        still = Gains(kp=zero, kv=zero, kp_self=0.0, kv_self=0.0)
        rows, lows, N, f_0, _trows, _toffs = qp_constraints(
            dyn, self._consts_t, tuple(at_rest), held, tuple(still), tuple(self._squeeze)
        )
        ok, k = True, np.zeros(N.shape[1])
        if N.shape[1]:
            prog = MathematicalProgram()
            kv = prog.NewContinuousVariables(N.shape[1], "k")
            prog.AddLinearConstraint(rows, lows, np.full(len(lows), np.inf), kv)
            prog.AddQuadraticCost(2.0 * np.eye(N.shape[1]), np.zeros(N.shape[1]), kv, is_convex=True)
            result = ClarabelSolver().Solve(prog)
            ok = result.is_success()
            k = result.get_x_val() if ok else k
        else:
            ok = bool(np.all(lows <= 1e-9))
        f_CB = f_0 + N @ k
        tau = -tau_g[self._fv].copy()
        for j in range(n):
            for a in range(self._start[j], self._start[j + 1]):
                o = g.o[a]
                P = g.contact_W[j]
                tau[a] += -(P[1] - o[1]) * f_CB[2 * j] + (P[0] - o[0]) * f_CB[2 * j + 1]
        return theta + tau / self._servo_kp, contact_components(f_CB, g.u), ok

    def _initialize(self, context, discrete_state):
        x, geom, desired = (
            self.state_input.Eval(context),
            self.geometry_input.Eval(context),
            self.desired_input.Eval(context),
        )
        theta_0 = x[self._fq].copy()
        ref, f_local, ok = self.preload(x, geom, desired)
        discrete_state.set_value(self._theta_0, theta_0)
        discrete_state.set_value(self._ref, ref)
        discrete_state.set_value(self._f_int, f_local)
        discrete_state.set_value(self._qp_failures, [0.0 if ok else 1.0])
        discrete_state.set_value(self._cmd, self.command(x, geom, desired, theta_0))

    def _step(self, context, discrete_state):
        x, geom, desired = (
            self.state_input.Eval(context),
            self.geometry_input.Eval(context),
            self.desired_input.Eval(context),
        )
        theta_0 = context.get_discrete_state(self._theta_0).value()
        discrete_state.set_value(self._cmd, self.command(x, geom, desired, theta_0))

    def qp_failures(self, context) -> int:
        """1 when the preload QP found no squeeze (the run then starts without one)."""
        return int(context.get_discrete_state(self._qp_failures).value()[0])


def set_servo_gains(plant, kp: float, kd: float) -> None:
    """Every joint actuator becomes PD-controlled, tau = kp (q_d - q) + kd (v_d - v)
    (clamped to its effort limit); for `add_plant_with_hand_and_objects(customize=)`."""
    for a in range(plant.num_actuators()):
        plant.get_joint_actuator(JointActuatorIndex(a)).set_controller_gains(PdControllerGains(p=kp, d=kd))


def add_velocity_servo(builder, plant, hand: Hand, grasp, estimator, desired_port, sc, zeta):
    """The eq. 28 command and the servo that realises it in Drake (all C++
    after the command, `make_servo_reference`) feeding the plant's
    desired-state inputs. Returns (servo, servo_reference diagram)."""
    servo = builder.AddNamedSystem(
        "eq. 28 velocity servo",
        VelocityServo(
            plant,
            hand,
            grasp,
            [sc.eq28.k] * len(zeta),
            sc.eq28.feed_forward,
            sc.eq28.self_motion,
            sc.servo.kp,
            sc.internal_force,
            sc.control_period,
        ),
    )
    servo.diagram_note = "θ̇ = K J_F⁺ C (ζ_d − ζ) (eq. 28), C = D_LB B\n+ null-space self-motion; preload at t = 0"
    builder.Connect(sensed_state_port(plant, estimator), servo.state_input)
    builder.Connect(estimator.geometry_output, servo.geometry_input)
    builder.Connect(desired_port, servo.desired_input)
    servo_pd = builder.AddNamedSystem("joint velocity servo", make_servo_reference(plant, hand, sc.plant.time_step))
    servo_pd.diagram_note = "x_d = (θ_ref + ∫θ̇ dt, θ̇) per finger\n→ the plant's PD actuators"
    builder.Connect(servo.theta_dot_cmd_output, servo_pd.GetInputPort("theta_dot_cmd"))
    builder.Connect(servo.theta_ref_output, servo_pd.GetInputPort("theta_ref"))
    for f in hand.fingers:
        inst = f.distal.model_instance()
        builder.Connect(servo_pd.GetOutputPort(f"{f.name}_desired_state"), plant.get_desired_state_input_port(inst))
    return servo, servo_pd


def make_servo_reference(plant, hand: Hand, time_step: float):
    """The servo's C++ part as one Diagram: a DiscreteTimeIntegrator (the
    plant's time step) integrates theta_dot_cmd, and per finger a MatrixGain
    selects [theta_ref + integral, theta_dot_cmd] in the finger's actuator
    order; outputs `<finger>_desired_state` for the plant's desired-state inputs."""
    from pydrake.systems.framework import DiagramBuilder

    inner = DiagramBuilder()
    nF = int(hand.finger_v.size)
    integ = inner.AddNamedSystem("servo integral", DiscreteTimeIntegrator(nF, time_step))
    mux = inner.AddNamedSystem("servo reference", Multiplexer([nF, nF, nF]))
    cmd = inner.ExportInput(integ.get_input_port(), "theta_dot_cmd")
    inner.ConnectInput(cmd, mux.get_input_port(2))
    inner.ExportInput(mux.get_input_port(0), "theta_ref")
    inner.Connect(integ.get_output_port(), mux.get_input_port(1))
    flat = {int(v): k for k, v in enumerate(hand.finger_v)}
    for f in hand.fingers:
        acts = plant.GetJointActuatorIndices(f.distal.model_instance())
        S = np.zeros((len(acts), nF))
        for row, a in enumerate(acts):
            S[row, flat[int(plant.get_joint_actuator(a).joint().velocity_start())]] = 1.0
        Z = np.zeros_like(S)
        gain = inner.AddNamedSystem(f"servo x_d {f.name}", MatrixGain(np.block([[S, S, Z], [Z, Z, S]])))
        inner.Connect(mux.get_output_port(), gain.get_input_port())
        inner.ExportOutput(gain.get_output_port(), f"{f.name}_desired_state")
    return inner.Build()
