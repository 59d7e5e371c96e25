"""The object-motion controller of eqs. 25-26 as a LeafSystem, with the
internal-force command f_int = N_B k_B chosen by a QP (MathematicalProgram).

    tau = J_F^T (B^T D_LB^T)^+ F + J_F^T N_B k_B                       (25)
    F   = Mbar_B (zeta_dd_d - K_V dzeta_dot - K_P dzeta) + hbar_B     (26)
    Mbar_B = B^T (M_B + D_LB^T J_F^-T M_F J_F^-1 D_LB) B
    hbar_B = B^T h_B + B^T D_LB^T J_F^-T (M_F d/dt(J_F^-1 D_LB) p_B_dot + h_F)

(eq. 26 prints K_V delta_zeta; the damping acts on delta_zeta_dot). M_F,
h_F (Coriolis minus gravity), M_B and h_B come from the plant; J_F is the
planar chain's Jacobian in closed form (equal to the plant's, tested);
d/dt(J_F^-1 D_LB) p_B_dot = J_F^-1 (D_LB_dot p_B_dot - J_F_dot theta_dot).

The arithmetic is in numba-compiled functions (`eq26`, `eq25`, `eq25_tau`,
`qp_constraints`); the LeafSystem gathers their inputs. Each control step
(every control_period, held) first updates the squeeze when it is due (every
internal_force.period), then computes the torque with it.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from pydrake.systems.framework import LeafSystem

from .contact_map import object_contact_map
from .hand import HandModel
from .scenario import InternalForce
from .smallmat import matmul, matvec, null_space, solve, tmatmul, tmatvec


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
        self._fv, self._ov = np.asarray(hand.finger_v, np.int64), np.asarray(hand.object_v, np.int64)
        self._fobj = np.array([fc.object for fc in grasp.finger_contacts], np.int64)
        self._R_f = np.array([grasp.objects[i].radius for i in self._fobj])
        self._nu = plant.num_actuators()
        self._force = internal_force
        self._mu = np.array([fc.friction for fc in grasp.finger_contacts])
        self._mu_O = np.array([oc.friction for oc in grasp.object_contacts])
        # position of each finger joint (finger by finger) in the actuator vector
        order = {int(v): a for a, v in enumerate(hand.actuated_v)}
        self._act_of_fv = np.array([order[int(v)] for v in hand.finger_v], np.int64)
        nx = plant.num_multibody_states()
        self.state_input = self.DeclareVectorInputPort("plant_state", nx)
        self.geometry_input = self.DeclareAbstractInputPort("geometry", AbstractValue.Make(None))
        self.desired_input = self.DeclareVectorInputPort("zeta_desired", 3 * self._I_M)
        # (normal, tangential) components of the internal force at each finger contact
        self._f_int = self.DeclareDiscreteState(2 * self._n)
        self._sampled = control_period > 0
        self._control_period = control_period
        # the QP runs every qp_every-th control step (its period is a multiple
        # of control_period), or as an event of its own when eq. 25 is not sampled
        self._qp_every = 0
        if self._sampled:
            # tau is computed every control_period and held (zero-order hold)
            self._tau = self.DeclareDiscreteState(plant.num_actuators())
            self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._step)
            self.tau_output = self.DeclareStateOutputPort("tau", self._tau)
            self._qp_every = max(1, round(internal_force.period / control_period))
        else:
            self.tau_output = self.DeclareVectorOutputPort("tau", plant.num_actuators(), self._calc_tau)
            if internal_force.mode == "qp":
                self.DeclarePeriodicDiscreteUpdateEvent(internal_force.period, 0.0, self._step)
        self.internal_force_output = self.DeclareStateOutputPort("internal_force", self._f_int)
        # initialization: the first squeeze, then the first tau that uses it
        self.DeclareInitializationDiscreteUpdateEvent(self._step)
        self.qp_failures = 0
        self._qp, self._qp_solver = None, ClarabelSolver()

    # --- eq. 25-26 -------------------------------------------------------
    def _dynamics(self, x):
        """M, C v and tau_g of the plant at state x."""
        plant, ctx = self._plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        return plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx), plant.CalcGravityGeneralizedForces(ctx)

    def _eq26_args(self, x, geom, desired):
        g = geom
        return (
            *self._dynamics(x), self._fv, self._ov, g.contact_W, g.o1, g.o2, g.theta_dot, g.pdot_B, g.pad_dir,
            g.D_LB, g.B, g.zeta, g.zeta_dot, self._R_f, self._fobj, desired, self._kp, self._kv,
        )  # fmt: skip

    def terms(self, x, geom, desired):
        """What eq. 25 needs at state x: (J, W, F, (M_B, h_B)), see `eq26`;
        M and h = C v - tau_g come from the plant."""
        J, W, F, M_B, h_B = eq26(*self._eq26_args(x, geom, desired))
        return J, W, F, (M_B, h_B)

    def _calc_tau(self, context, output):
        output.SetFromVector(self.tau(context))

    def _step(self, context, discrete_state):
        """A control step: when the squeeze is due (always at initialization)
        the QP picks it on this step's inputs, then the sampled torque uses it."""
        geom = self.geometry_input.Eval(context)
        args = self._eq26_args(self.state_input.Eval(context), geom, self.desired_input.Eval(context))
        local = context.get_discrete_state(self._f_int).value()
        if self._force.mode == "qp" and self._qp_due(context):
            new = self._qp_solve(args, geom)
            if new is None:
                self.qp_failures += 1
            else:
                discrete_state.set_value(self._f_int, new)
                new.flags.writeable = False  # as the state's own value(): one compiled signature
                local = new
        if self._sampled:
            tau = eq25_tau(*args, local, geom.u, self._act_of_fv, self._nu)
            discrete_state.set_value(self._tau, tau)

    def _qp_due(self, context) -> bool:
        if self._qp_every <= 1:  # QP event of its own, or every control step
            return True
        return round(context.get_time() / self._control_period) % self._qp_every == 0

    def tau(self, context, f_int_local=None) -> np.ndarray:
        """Eq. 25 for the current inputs, in actuator order (one compiled call)."""
        geom = self.geometry_input.Eval(context)
        if f_int_local is None:
            f_int_local = context.get_discrete_state(self._f_int).value()
        args = self._eq26_args(self.state_input.Eval(context), geom, self.desired_input.Eval(context))
        return eq25_tau(*args, f_int_local, geom.u, self._act_of_fv, self._nu)

    # --- internal-force command --------------------------------------------
    def internal_force_qp(self, x, geom, desired):
        """Smallest N_B k_B such that f_CB = f_0 + N_B k_B and the eq. 11 force
        between objects all have normal component >= min_normal and lie in
        the cone of friction friction_margin * mu. Returns local components
        (normal, tangential) per finger contact, or None if infeasible."""
        return self._qp_solve(self._eq26_args(x, geom, desired), geom)

    def _qp_solve(self, args, geom):
        f = self._force
        rows, lows, N = qp_constraints(*args, geom.D_O, geom.u, geom.n_O, self._mu, self._mu_O, f.min_normal, f.friction_margin)
        if self._qp is None:  # min |k|^2 s.t. rows k >= lows; built once, coefficients updated
            prog = MathematicalProgram()
            k = prog.NewContinuousVariables(N.shape[1], "k")
            binding = prog.AddLinearConstraint(rows, lows, np.full(len(lows), np.inf), k)
            prog.AddQuadraticCost(2.0 * np.eye(N.shape[1]), np.zeros(N.shape[1]), k, is_convex=True)
            self._qp = (prog, binding, np.full(len(lows), np.inf))
        prog, binding, upper = self._qp
        binding.evaluator().UpdateCoefficients(rows, lows, upper)
        result = self._qp_solver.Solve(prog)
        if not result.is_success():
            return None
        return contact_components(matvec(N, result.get_x_val()), geom.u)


@njit(cache=True, error_model="numpy")
def eq26(M, Cv, tau_g, fv, ov, P, o1, o2, theta_dot, pdot_B, pad_dir, D_LB, B, zeta, zeta_dot, R_f, fobj, desired, kp, kv):
    """J (n x 2 x 2 diagonal blocks of J_F, eq. 23), W = B^T D_LB^T and F of
    eq. 26, with M_B and h_B (rows/columns ov of the plant's M and
    h = C v - tau_g).

    J_j = [z x (P_j - o1_j), z x (P_j - o2_j)] at the contact point P_j of
    finger j (equal to the plant's CalcJacobianTranslationalVelocity,
    tests/test_sim.py). d/dt(J_F^-1 D_LB) p_B_dot = J_F^-1 a with
    a_j = D_LB_dot p_B_dot - J_F_dot theta_dot, total time derivatives (the
    contact point moves): r = R u, u_dot = psi_dot e(psi), so
    D_LB_dot p_B_dot = omega_B psi_dot R e^perp; P = o2 + s e(psi) + ..., so
    J_F_dot theta_dot = -w1^2 (o2 - o1) - w2^2 (P - o2) + w2 s_dot e^perp
    (tests/test_controller.py checks this against finite differences):
      Mbar_B = B^T M_B B + (J_F^-1 D_LB B)^T M_F (J_F^-1 D_LB B)
      hbar_B = B^T h_B + (D_LB B)^T J_F^-T (M_F J_F^-1 a + h_F)."""
    n, I_M, nB = P.shape[0], B.shape[1], ov.size
    nF = 2 * n
    h = Cv - tau_g
    M_F, M_B, h_F, h_B = np.empty((nF, nF)), np.empty((nB, nB)), h[fv], h[ov]
    for a in range(nF):
        for b in range(nF):
            M_F[a, b] = M[fv[a], fv[b]]
    for a in range(nB):
        for b in range(nB):
            M_B[a, b] = M[ov[a], ov[b]]
    J, Ji, Jia = np.empty((n, 2, 2)), np.empty((n, 2, 2)), np.empty(nF)
    DB = matmul(D_LB, B)
    JDB = np.empty((nF, I_M))
    for j in range(n):
        d1x, d1y = P[j, 0] - o1[j, 0], P[j, 1] - o1[j, 1]
        d2x, d2y = P[j, 0] - o2[j, 0], P[j, 1] - o2[j, 1]
        J[j, 0, 0], J[j, 0, 1], J[j, 1, 0], J[j, 1, 1] = -d1y, -d2y, d1x, d2x
        det = d1x * d2y - d1y * d2x
        Ji[j, 0, 0], Ji[j, 0, 1], Ji[j, 1, 0], Ji[j, 1, 1] = d2x / det, d2y / det, -d1x / det, -d1y / det
        w1 = theta_dot[2 * j]
        w2 = w1 + theta_dot[2 * j + 1]  # link-2 angular rate psi_dot
        i = fobj[j]
        px, py = -pad_dir[j, 1], pad_dir[j, 0]  # e(psi)^perp
        o21x, o21y = o2[j, 0] - o1[j, 0], o2[j, 1] - o1[j, 1]
        # s_dot: rate of the contact point along the pad, from s = (P - o2) . e(psi)
        s_dot = (
            (pdot_B[3 * i] + w1 * o21y) * pad_dir[j, 0]
            + (pdot_B[3 * i + 1] - w1 * o21x) * pad_dir[j, 1]
            + R_f[j] * w2
            + w2 * (d2x * px + d2y * py)
        )
        k = w2 * (R_f[j] * pdot_B[3 * i + 2] - s_dot)
        ax = k * px + w1 * w1 * o21x + w2 * w2 * d2x
        ay = k * py + w1 * w1 * o21y + w2 * w2 * d2y
        Jia[2 * j] = Ji[j, 0, 0] * ax + Ji[j, 0, 1] * ay
        Jia[2 * j + 1] = Ji[j, 1, 0] * ax + Ji[j, 1, 1] * ay
        for c in range(I_M):
            JDB[2 * j, c] = Ji[j, 0, 0] * DB[2 * j, c] + Ji[j, 0, 1] * DB[2 * j + 1, c]
            JDB[2 * j + 1, c] = Ji[j, 1, 0] * DB[2 * j, c] + Ji[j, 1, 1] * DB[2 * j + 1, c]
    Mbar = tmatmul(B, matmul(M_B, B)) + tmatmul(JDB, matmul(M_F, JDB))
    y = matvec(M_F, Jia) + h_F
    z = np.empty(nF)
    for j in range(n):  # J_j^-T y_j
        z[2 * j] = Ji[j, 0, 0] * y[2 * j] + Ji[j, 1, 0] * y[2 * j + 1]
        z[2 * j + 1] = Ji[j, 0, 1] * y[2 * j] + Ji[j, 1, 1] * y[2 * j + 1]
    hbar = tmatvec(B, h_B) + tmatvec(DB, z)
    e = np.empty(I_M)
    for c in range(I_M):
        e[c] = desired[2 * I_M + c] - kv[c] * (zeta_dot[c] - desired[I_M + c]) - kp[c] * (zeta[c] - desired[c])
    F = matvec(Mbar, e) + hbar
    return J, DB.T.copy(), F, M_B, h_B


@njit(cache=True, error_model="numpy")
def internal_world(local, u):
    """World contact forces from (normal, tangential) components per finger
    contact: the normal is -u (into the object), the tangent its perpendicular."""
    n = u.shape[0]
    f = np.empty(2 * n)
    for j in range(n):
        fn, ft = local[2 * j], local[2 * j + 1]
        f[2 * j] = -fn * u[j, 0] + ft * u[j, 1]
        f[2 * j + 1] = -fn * u[j, 1] - ft * u[j, 0]
    return f


@njit(cache=True, error_model="numpy")
def eq25(J, W, F, f_int, act_of_fv, nu):
    """Eq. 25 in actuator order: f_CB = W^+ F + (I - W^+ W) f_int with
    W^+ = W^T (W W^T)^-1, tau = J_F^T f_CB."""
    I_M, nF = W.shape
    rhs = np.empty((I_M, 2))
    rhs[:, 0] = F
    rhs[:, 1] = matvec(W, f_int)
    Y = solve(matmul(W, W.T.copy()), rhs)
    f = f_int + tmatvec(W, Y[:, 0] - Y[:, 1])
    tau = np.zeros(nu)
    for j in range(nF // 2):
        for c in range(2):
            tau[act_of_fv[2 * j + c]] = J[j, 0, c] * f[2 * j] + J[j, 1, c] * f[2 * j + 1]
    return tau


@njit(cache=True, error_model="numpy")
def contact_components(f, u):
    """(normal, tangential) components per finger contact of world forces f:
    the inverse of internal_world."""
    n = u.shape[0]
    local = np.empty(2 * n)
    for j in range(n):
        local[2 * j] = -(f[2 * j] * u[j, 0] + f[2 * j + 1] * u[j, 1])
        local[2 * j + 1] = f[2 * j] * u[j, 1] - f[2 * j + 1] * u[j, 0]
    return local


@njit(cache=True, error_model="numpy")
def qp_constraints(M, Cv, tau_g, fv, ov, P, o1, o2, theta_dot, pdot_B, pad_dir, D_LB, B, zeta, zeta_dot, R_f, fobj, desired, kp, kv, D_O, u, n_O, mu, mu_O, fmin, margin):
    """The internal-force QP's constraints rows k >= lows on f_CB = f_0 + N k,
    f_0 = W^+ F (eq. 26), N an orthonormal basis of Ker W (N_B): every finger
    force (normal -u_j) and every eq. 11 force between objects, f_CO = C f_CB + c
    (D_O_dot p_B_dot neglected; normal n_O), has normal component >= fmin and
    lies in the cone of friction margin * mu. Returns (rows, lows, N)."""
    _, W, F, M_B, h_B = eq26(M, Cv, tau_g, fv, ov, P, o1, o2, theta_dot, pdot_B, pad_dir, D_LB, B, zeta, zeta_dot, R_f, fobj, desired, kp, kv)
    N = null_space(W)
    C, c = object_contact_map(D_LB, D_O, M_B, h_B, np.zeros(D_O.shape[0]))
    n, r, k = u.shape[0], n_O.shape[0], N.shape[1]
    f_0 = tmatvec(W, solve(matmul(W, W.T.copy()), F.reshape(-1, 1))[:, 0])
    rows, lows = np.empty((3 * (n + r), k)), np.empty(3 * (n + r))
    CN, Cf = matmul(C, N), matvec(C, f_0) + c
    for s in range(n + r):
        if s < n:
            nx, ny, m = -u[s, 0], -u[s, 1], margin * mu[s]
            Gx, Gy, gx, gy = N[2 * s], N[2 * s + 1], f_0[2 * s], f_0[2 * s + 1]
        else:
            t = s - n
            nx, ny, m = n_O[t, 0], n_O[t, 1], margin * mu_O[t]
            Gx, Gy, gx, gy = CN[2 * t], CN[2 * t + 1], Cf[2 * t], Cf[2 * t + 1]
        tx, ty = -ny, nx
        for row, (ax, ay) in enumerate(((nx, ny), (m * nx - tx, m * ny - ty), (m * nx + tx, m * ny + ty))):
            rows[3 * s + row] = ax * Gx + ay * Gy
            lows[3 * s + row] = -(ax * gx + ay * gy)
        lows[3 * s] += fmin
    return rows, lows, N


@njit(cache=True, error_model="numpy")
def eq25_tau(M, Cv, tau_g, fv, ov, P, o1, o2, theta_dot, pdot_B, pad_dir, D_LB, B, zeta, zeta_dot, R_f, fobj, desired, kp, kv, f_local, u, act_of_fv, nu):
    """eq25(eq26(...)) with the internal force given by its contact-frame
    components: the controller's per-step torque in one call."""
    J, W, F, _, _ = eq26(M, Cv, tau_g, fv, ov, P, o1, o2, theta_dot, pdot_B, pad_dir, D_LB, B, zeta, zeta_dot, R_f, fobj, desired, kp, kv)
    return eq25(J, W, F, internal_world(f_local, u), act_of_fv, nu)
