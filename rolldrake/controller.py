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
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from pydrake.systems.framework import LeafSystem

from .forces import object_contact_map
from .hand import HandModel
from .scenario import InternalForce


def perp(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


class RollingController(LeafSystem):
    """Inputs `plant_state`, `geometry` (from ZetaEstimator), `zeta_desired`
    ([zeta_d, zeta_d_dot, zeta_d_ddot]); output `tau` (actuator order)."""

    def __init__(self, plant, hand: HandModel, grasp, kp, kv, internal_force: InternalForce, control_period: float = 0.0):
        super().__init__()
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._kp, self._kv = np.asarray(kp, float), np.asarray(kv, float)
        self._I_M = len(kp)
        self._n = len(hand.fingers)
        self._fv, self._ov = hand.finger_v, hand.object_v
        self._ixF, self._ixB = np.ix_(self._fv, self._fv), np.ix_(self._ov, self._ov)
        self._fobj = np.array([fc.object for fc in grasp.finger_contacts])
        self._R_f = np.array([grasp.objects[i].radius for i in self._fobj])
        self._nu = plant.num_actuators()
        self._force = internal_force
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
        self._sampled = control_period > 0
        if self._sampled:
            # tau is computed every control_period and held (zero-order hold)
            self._tau = self.DeclareDiscreteState(plant.num_actuators())
            self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._update_tau)
            self.tau_output = self.DeclareStateOutputPort("tau", self._tau)
        else:
            self.tau_output = self.DeclareVectorOutputPort("tau", plant.num_actuators(), self._calc_tau)
        self.internal_force_output = self.DeclareStateOutputPort("internal_force", self._f_int)
        if internal_force.mode == "qp":
            self.DeclarePeriodicDiscreteUpdateEvent(internal_force.period, 0.0, self._update_internal_force)
        # one initialization event: the first squeeze, then the first tau that uses it
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.qp_failures = 0
        self._qp, self._qp_solver = None, ClarabelSolver()

    # --- eq. 25-26 -------------------------------------------------------
    def terms(self, x, geom, desired):
        """What eq. 25 needs at state x: (J, W, F, (M_B, h_B)).

        J holds the n 2x2 diagonal blocks of J_F (eq. 23): for the contact
        material point P of finger j, [z x (P - o1), z x (P - o2)] from the
        joint origins, equal to the plant's CalcJacobianTranslationalVelocity
        (tests/test_sim.py). W = B^T D_LB^T; F is eq. 26. M and h = C v - tau_g
        come from the plant."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        M = plant.CalcMassMatrix(ctx)
        h = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        M_F, M_B = M[self._ixF], M[self._ixB]
        h_F, h_B = h[self._fv], h[self._ov]
        P, o1, o2 = geom.contact_W, geom.o1, geom.o2
        d1, d2 = P - o1, P - o2
        n = len(P)
        # J_j = [[-d1y, -d2y], [d1x, d2x]],  J_j^-1 = [[d2x, d2y], [-d1x, -d1y]] / (d1 x d2)
        J = np.empty((n, 2, 2))
        J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1] = -d1[:, 1], -d2[:, 1], d1[:, 0], d2[:, 0]
        det = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])[:, None]
        Ji = np.empty((n, 2, 2))
        Ji[:, 0, :], Ji[:, 1, :] = d2 / det, -d1 / det
        w1 = geom.theta_dot[0::2]
        w2 = w1 + geom.theta_dot[1::2]  # link-2 angular rate psi_dot
        # a = D_LB_dot p_B_dot - J_F_dot theta_dot: r = R u with u_dot = psi_dot e(psi),
        # D_dot p_dot = omega (-r_dot_y, r_dot_x); J_dot theta_dot = -w1^2 (o2 - o1) - w2^2 (P - o2)
        k = (self._R_f * w2 * geom.pdot_B[2::3][self._fobj])[:, None]
        a = k * (geom.pad_dir @ self._PERP) + (w1 * w1)[:, None] * (o2 - o1) + (w2 * w2)[:, None] * d2
        D_LB, B = geom.D_LB, geom.B
        DB = D_LB @ B
        JDB = (Ji @ DB.reshape(n, 2, -1)).reshape(2 * n, -1)  # J_F^-1 D_LB B
        Mbar = B.T @ M_B @ B + JDB.T @ M_F @ JDB
        y = M_F @ (Ji @ a[:, :, None]).reshape(-1) + h_F
        hbar = B.T @ h_B + DB.T @ (Ji.transpose(0, 2, 1) @ y.reshape(n, 2, 1)).reshape(-1)
        I_M = self._I_M
        zd, zd_dot, zd_ddot = desired[:I_M], desired[I_M : 2 * I_M], desired[2 * I_M :]
        F = Mbar @ (zd_ddot - self._kv * (geom.zeta_dot - zd_dot) - self._kp * (geom.zeta - zd)) + hbar
        return J, DB.T, F, (M_B, h_B)

    _PERP = np.array([[0.0, 1.0], [-1.0, 0.0]])  # v @ _PERP = (-v_y, v_x)

    def _internal_world(self, local, geom):
        """World contact forces from (normal, tangential) components; the
        normal is -u (into the object), the tangent perp(normal)."""
        ln = local.reshape(-1, 2)
        return (geom.u * -ln[:, :1] + (geom.u @ self._PERP) * -ln[:, 1:]).ravel()

    def _calc_tau(self, context, output):
        output.SetFromVector(self.tau(context))

    def _update_tau(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._tau).SetFromVector(self.tau(context))

    def _initialize(self, context, discrete_state):
        local = context.get_discrete_state(self._f_int).value()
        if self._force.mode == "qp":
            x, geom = self.state_input.Eval(context), self.geometry_input.Eval(context)
            new = self.internal_force_qp(x, geom, self.desired_input.Eval(context))
            if new is None:
                self.qp_failures += 1
            else:
                local = new
                discrete_state.get_mutable_vector(self._f_int).SetFromVector(local)
        if self._sampled:
            discrete_state.get_mutable_vector(self._tau).SetFromVector(self.tau(context, local))

    def tau(self, context, f_int_local=None) -> np.ndarray:
        """Eq. 25 for the current inputs, in actuator order:
        f_CB = W^+ F + (I - W^+ W) f_int,  W^+ = W^T (W W^T)^-1, tau = J_F^T f_CB."""
        x = self.state_input.Eval(context)
        geom = self.geometry_input.Eval(context)
        J, W, F, _ = self.terms(x, geom, self.desired_input.Eval(context))
        if f_int_local is None:
            f_int_local = context.get_discrete_state(self._f_int).value()
        f_int = self._internal_world(f_int_local, geom)
        Y = np.linalg.solve(W @ W.T, np.column_stack([F, W @ f_int]))
        f_cmd = f_int + W.T @ (Y[:, 0] - Y[:, 1])
        u = np.empty(self._nu)
        u[self._act_of_fv] = (J.transpose(0, 2, 1) @ f_cmd.reshape(-1, 2, 1)).reshape(-1)
        return u

    # --- internal-force command --------------------------------------------
    def internal_force_qp(self, x, geom, desired):
        """Smallest N_B k_B such that f_CB = f_0 + N_B k_B and the eq. 11 force
        between objects all have normal component >= min_normal and lie in
        the cone of friction friction_margin * mu. Returns local components
        (normal, tangential) per finger contact, or None if infeasible."""
        J, W, F, (M_B, h_B) = self.terms(x, geom, desired)
        f_0 = W.T @ np.linalg.solve(W @ W.T, F)  # (B^T D_LB^T)^+ F
        _, _, Vt = np.linalg.svd(W)
        N = Vt[W.shape[0] :].T  # orthonormal basis of Ker W (N_B)
        D_LB, D_O = geom.D_LB, geom.D_O
        C, c = object_contact_map(D_LB, D_O, M_B, h_B)  # eq. 11, D_O_dot p_B_dot neglected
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
        for t_idx in range(len(geom.n_O)):
            n_li = geom.n_O[t_idx]
            cone(C[2 * t_idx : 2 * t_idx + 2] @ N, C[2 * t_idx : 2 * t_idx + 2] @ f_0 + c[2 * t_idx : 2 * t_idx + 2], n_li, self._mu_O[t_idx])
        if self._qp is None:  # min |k|^2 s.t. rows k >= lows; built once, coefficients updated
            prog = MathematicalProgram()
            k = prog.NewContinuousVariables(N.shape[1], "k")
            binding = prog.AddLinearConstraint(np.array(rows), np.array(lows), np.full(len(lows), np.inf), k)
            prog.AddQuadraticCost(2.0 * np.eye(N.shape[1]), np.zeros(N.shape[1]), k, is_convex=True)
            self._qp = (prog, binding)
        prog, binding = self._qp
        binding.evaluator().UpdateCoefficients(np.array(rows), np.array(lows), np.full(len(lows), np.inf))
        result = self._qp_solver.Solve(prog)
        if not result.is_success():
            return None
        f_int = N @ result.get_x_val()
        n_dir = -geom.u
        t_dir = n_dir @ self._PERP
        fi = f_int.reshape(-1, 2)
        return np.column_stack([(fi * n_dir).sum(1), (fi * t_dir).sum(1)]).ravel()

    def _update_internal_force(self, context, discrete_state):
        x = self.state_input.Eval(context)
        local = self.internal_force_qp(x, self.geometry_input.Eval(context), self.desired_input.Eval(context))
        if local is None:
            self.qp_failures += 1
            return
        discrete_state.get_mutable_vector(self._f_int).SetFromVector(local)
