"""The object-motion controller of eqs. 25-26 as a LeafSystem, with the
internal-force command f_int = N_B k_B chosen by a QP (MathematicalProgram).

    tau = J_F^T (B^T D_LB^T)^+ F + J_F^T N_B k_B                       (25)
    F   = Mbar_B (zeta_dd_d - K_V dzeta_dot - K_P dzeta) + hbar_B     (26)
    Mbar_B = B^T (M_B + D_LB^T J_F^-T M_F J_F^-1 D_LB) B
    hbar_B = B^T h_B + B^T D_LB^T J_F^-T (M_F d/dt(J_F^-1 D_LB) p_B_dot + h_F)

(eq. 26 prints K_V delta_zeta; the damping acts on delta_zeta_dot). M_F,
h_F (Coriolis minus gravity), M_B, h_B and J_F come from the plant.
d/dt(J_F^-1 D_LB) p_B_dot = J_F^-1 (D_LB_dot p_B_dot - J_F_dot theta_dot).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import MathematicalProgram, Solve
from pydrake.systems.framework import BasicVector, LeafSystem

from .hand import HandModel
from .scenario import InternalForce


def perp(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


class RollingController(LeafSystem):
    """Inputs `plant_state`, `geometry` (from ZetaEstimator), `zeta_desired`
    ([zeta_d, zeta_d_dot, zeta_d_ddot]); output `tau` (actuator order)."""

    def __init__(self, plant, hand: HandModel, grasp, kp, kv, internal_force: InternalForce):
        super().__init__()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._hand, self._grasp = hand, grasp
        self._KP, self._KV = np.diag(kp), np.diag(kv)
        self._I_M = len(kp)
        self._n = len(hand.fingers)
        self._force = internal_force
        self._world = plant.world_frame()
        self._mu = np.array([fc.friction for fc in grasp.finger_contacts])
        self._mu_O = np.array([oc.friction for oc in grasp.object_contacts])
        # position of each finger joint (finger by finger) in the actuator vector
        order = {int(v): a for a, v in enumerate(hand.actuated_v)}
        self._act_of_fv = np.array([order[int(v)] for v in hand.finger_v])
        nx = plant.num_multibody_states()
        self.state_input = self.DeclareVectorInputPort("plant_state", nx)
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.desired_input = self.DeclareVectorInputPort("zeta_desired", 3 * self._I_M)
        # (normal, tangential) components of the internal force at each finger contact
        self._f_int = self.DeclareDiscreteState(2 * self._n)
        self.tau_output = self.DeclareVectorOutputPort("tau", plant.num_actuators(), self._calc_tau)
        self.internal_force_output = self.DeclareVectorOutputPort(
            "internal_force", BasicVector(2 * self._n), self._calc_internal, {self.discrete_state_ticket(self._f_int)}
        )
        if internal_force.mode == "qp":
            self.DeclareInitializationDiscreteUpdateEvent(self._update_internal_force)
            self.DeclarePeriodicDiscreteUpdateEvent(internal_force.period, 0.0, self._update_internal_force)
        self.qp_failures = 0

    # --- eq. 25-26 -------------------------------------------------------
    def terms(self, x, geom, desired):
        """Everything eq. 25 needs at state x: returns (J_F, W, W_pinv, f_0, extras)."""
        plant, ctx, hand = self._plant, self._ctx, self._hand
        plant.SetPositionsAndVelocities(ctx, x)
        M = plant.CalcMassMatrix(ctx)
        h = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        fv, ov = hand.finger_v, hand.object_v
        M_F, M_B = M[np.ix_(fv, fv)], M[np.ix_(ov, ov)]
        h_F, h_B = h[fv], h[ov]
        n, nv = self._n, plant.num_velocities()
        v = x[plant.num_positions() :]
        J_F = np.zeros((2 * n, 2 * n))
        a = np.zeros(2 * n)  # D_LB_dot p_B_dot - J_F_dot theta_dot
        for j, (f, fc) in enumerate(zip(hand.fingers, self._grasp.finger_contacts)):
            p = np.array([[geom.pad_s[j]], [0.0], [0.0]])
            frame = f.link2.body_frame()
            Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV, frame, p, self._world, self._world)
            J_F[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = Jv[:2, list(f.joint_v)]
            Jdv = plant.CalcBiasTranslationalAcceleration(ctx, JacobianWrtVariable.kV, frame, p, self._world, self._world)
            i = fc.object
            R = hand.objects[i].radius
            psi_dot = v[f.joint_v[0]] + v[f.joint_v[1]]
            psi_dir = perp(geom.u[j])  # e(psi), the pad direction (u = -n_pad)
            r_dot = R * psi_dot * psi_dir
            omega = geom.pdot_B[3 * i + 2]
            a[2 * j : 2 * j + 2] = omega * np.array([-r_dot[1], r_dot[0]]) - Jdv[:2, 0]
        D_LB, B = geom.D_LB, geom.B
        JinvD = np.linalg.solve(J_F, D_LB)
        Mbar = B.T @ (M_B + JinvD.T @ M_F @ JinvD) @ B
        hbar = B.T @ h_B + B.T @ D_LB.T @ np.linalg.solve(J_F.T, M_F @ np.linalg.solve(J_F, a) + h_F)
        I_M = self._I_M
        zd, zd_dot, zd_ddot = desired[:I_M], desired[I_M : 2 * I_M], desired[2 * I_M :]
        F = Mbar @ (zd_ddot - self._KV @ (geom.zeta_dot - zd_dot) - self._KP @ (geom.zeta - zd)) + hbar
        W = B.T @ D_LB.T
        W_pinv = W.T @ np.linalg.inv(W @ W.T)
        return J_F, W, W_pinv, W_pinv @ F, (M_B, h_B)

    def _internal_world(self, local, geom):
        n_dir = -geom.u  # contact normals, into the objects
        t_dir = np.column_stack([-n_dir[:, 1], n_dir[:, 0]])
        ln = local.reshape(-1, 2)
        return (ln[:, :1] * n_dir + ln[:, 1:] * t_dir).ravel()

    def _calc_tau(self, context, output):
        x = self.state_input.Eval(context)
        geom = self.geometry_input.Eval(context)
        J_F, W, W_pinv, f_0, _ = self.terms(x, geom, self.desired_input.Eval(context))
        f_int = self._internal_world(context.get_discrete_state(self._f_int).value(), geom)
        f_cmd = f_0 + f_int - W_pinv @ (W @ f_int)  # N_B k_B: the part of f_int in Ker W
        tau_f = J_F.T @ f_cmd
        u = np.zeros(self._plant.num_actuators())
        u[self._act_of_fv] = tau_f
        output.SetFromVector(u)

    def _calc_internal(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._f_int).value())

    # --- internal-force command --------------------------------------------
    def internal_force_qp(self, x, geom, desired):
        """Smallest N_B k_B such that f_CB = f_0 + N_B k_B and the eq. 11 force
        between objects all have normal component >= min_normal and lie in
        the cone of friction friction_margin * mu. Returns local components
        (normal, tangential) per finger contact, or None if infeasible."""
        J_F, W, W_pinv, f_0, (M_B, h_B) = self.terms(x, geom, desired)
        _, _, Vt = np.linalg.svd(W)
        N = Vt[W.shape[0] :].T  # orthonormal basis of Ker W (N_B)
        D_LB, D_O = geom.D_LB, geom.D_O
        Minv = np.diag(1.0 / np.diag(M_B))
        S = np.linalg.inv(D_O @ Minv @ D_O.T)
        C = -S @ D_O @ Minv @ D_LB.T  # eq. 11: f_CO = C f_CB + c (at the current state,
        c = S @ D_O @ Minv @ h_B  # neglecting D_O_dot p_B_dot)
        rows, lows = [], []
        fmin, marg = self._force.min_normal, self._force.friction_margin

        def cone(Gk, g0, normal, mu):
            # force = Gk k + g0 (2-vector); normal . force >= fmin; |t . force| <= m mu normal . force
            t = perp(normal)
            m = marg * mu
            rows.extend([normal @ Gk, (m * normal - t) @ Gk, (m * normal + t) @ Gk])
            lows.extend([fmin - normal @ g0, -(m * normal - t) @ g0, -(m * normal + t) @ g0])

        for j in range(self._n):
            cone(N[2 * j : 2 * j + 2], f_0[2 * j : 2 * j + 2], -geom.u[j], self._mu[j])
        g = geom.grasp
        for t_idx in range(g.r):
            _, _, n_li = g.object_contact_points(t_idx)
            cone(C[2 * t_idx : 2 * t_idx + 2] @ N, C[2 * t_idx : 2 * t_idx + 2] @ f_0 + c[2 * t_idx : 2 * t_idx + 2], n_li, self._mu_O[t_idx])
        prog = MathematicalProgram()
        k = prog.NewContinuousVariables(N.shape[1], "k")
        prog.AddLinearConstraint(np.array(rows), np.array(lows), np.full(len(lows), np.inf), k)
        prog.AddQuadraticCost(2.0 * np.eye(N.shape[1]), np.zeros(N.shape[1]), k, is_convex=True)
        result = Solve(prog)
        if not result.is_success():
            return None
        f_int = N @ result.GetSolution(k)
        n_dir = -geom.u
        t_dir = np.column_stack([-n_dir[:, 1], n_dir[:, 0]])
        fi = f_int.reshape(-1, 2)
        return np.column_stack([(fi * n_dir).sum(1), (fi * t_dir).sum(1)]).ravel()

    def _update_internal_force(self, context, discrete_state):
        x = self.state_input.Eval(context)
        local = self.internal_force_qp(x, self.geometry_input.Eval(context), self.desired_input.Eval(context))
        if local is None:
            self.qp_failures += 1
            return
        discrete_state.get_mutable_vector(self._f_int).SetFromVector(local)
